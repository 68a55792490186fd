"""Microphone input: sounddevice (PortAudio) resampled to 16 kHz with soxr, or a null source.

Every source hands out mono int16 blocks at :data:`SAMPLE_RATE` (what the speech recogniser's
acoustic model was trained on). Sound cards rarely run at 16 kHz, so the real source captures at
the device's own rate and resamples with soxr's streaming resampler (a proper band-limited
resampler: naive decimation aliases and ruins recognition). :class:`ArraySource` plays a recording
in real time, the microphone's simulated twin for tests, benchmarks and the demo.
"""

from __future__ import annotations

import logging
import os
import queue
import threading
import time
import wave
from abc import ABC, abstractmethod

import numpy as np

from drivers.errors import DriverError, MissingDriverDependency

log = logging.getLogger(__name__)

SAMPLE_RATE = 16000


def resample(samples: np.ndarray, from_rate: int, to_rate: int = SAMPLE_RATE) -> np.ndarray:
    """A whole recording at another rate, as int16 (soxr, high quality)."""
    if from_rate == to_rate:
        return np.asarray(samples, dtype=np.int16)
    import soxr

    out = soxr.resample(np.asarray(samples, dtype=np.float32), from_rate, to_rate, quality="HQ")
    return np.clip(np.round(out), -32768, 32767).astype(np.int16)


class RecordingError(DriverError):
    """A recording that cannot be read (not 16-bit PCM WAV, truncated, missing)."""


def read_recording(path: str | os.PathLike[str]) -> np.ndarray:
    """A recording as 16 kHz mono int16: 16-bit PCM WAV at any rate (resampled with soxr,
    channels averaged), or raw 16 kHz signed 16-bit little-endian (``.raw``)."""
    path = os.fspath(path)
    if path.lower().endswith(".raw"):
        try:
            return np.fromfile(path, dtype="<i2")
        except OSError as exc:
            raise RecordingError(f"{path}: {exc.strerror or exc}") from exc
    try:
        with wave.open(path, "rb") as w:
            if w.getsampwidth() != 2:
                raise RecordingError(f"{path}: only 16-bit PCM WAV is supported")
            rate, channels = w.getframerate(), w.getnchannels()
            data = np.frombuffer(w.readframes(w.getnframes()), dtype="<i2")
    except OSError as exc:
        raise RecordingError(f"{path}: {exc.strerror or exc}") from exc
    except (wave.Error, EOFError) as exc:
        raise RecordingError(f"{path} is not a WAV file: {exc}") from exc
    if channels > 1:
        data = data.reshape(-1, channels).mean(axis=1).astype(np.int16)
    return resample(data, rate)


def write_recording(
    path: str | os.PathLike[str], samples: np.ndarray, rate: int = SAMPLE_RATE
) -> None:
    """Mono int16 samples as a 16-bit PCM WAV file."""
    with wave.open(os.fspath(path), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(rate)
        w.writeframes(np.asarray(samples, dtype="<i2").tobytes())


def quiet_room(seconds: float, rms: float = 20.0, seed: int = 7) -> np.ndarray:
    """A quiet room (-64 dBFS at the default) as a microphone hears it between words.

    For recordings played as a microphone: a real one never gives digital zeros, and speech
    after zeros was measured to be misheard ("three" as "two")."""
    noise = np.random.default_rng(seed).normal(0.0, rms, round(SAMPLE_RATE * seconds))
    return noise.round().astype(np.int16)


class AudioSource(ABC):
    name = "audio-in"
    sample_rate = SAMPLE_RATE

    @classmethod
    @abstractmethod
    def check(cls) -> bool:
        """Whether this source can run here; no side effects."""

    @abstractmethod
    def start(self) -> None:
        """Begin capturing."""

    @abstractmethod
    def read(self, timeout_s: float = 0.1) -> np.ndarray | None:
        """The next block of int16 samples at 16 kHz, or None if none came within the timeout."""

    @property
    def finished(self) -> bool:
        """True when a finite source (a recording) has nothing more to give."""
        return False

    def close(self) -> None:  # noqa: B027 (optional hook: most sources have nothing to free)
        """Stop capturing; safe to call twice."""


def _input_device_rate() -> int | None:
    try:
        import sounddevice as sd
    except (ImportError, OSError):
        return None
    try:
        info = sd.query_devices(kind="input")
    except Exception:  # PortAudio raises its own error types when there is no device
        return None
    return int(info["default_samplerate"]) if info else None


class SounddeviceSource(AudioSource):
    """The default input device at its own rate, resampled to 16 kHz in the capture callback."""

    name = "sounddevice"

    def __init__(self, block_s: float = 0.02, device: int | str | None = None) -> None:
        try:
            import sounddevice as sd
            import soxr
        except (ImportError, OSError) as exc:
            raise MissingDriverDependency(
                "sounddevice and soxr are needed for a microphone"
            ) from exc
        self._sd = sd
        info = sd.query_devices(device, kind="input")
        self.device_rate = int(info["default_samplerate"])
        self._resampler = soxr.ResampleStream(self.device_rate, SAMPLE_RATE, 1, dtype="float32")
        self._queue: queue.Queue[np.ndarray] = queue.Queue(maxsize=500)
        self._block = max(1, int(self.device_rate * block_s))
        self._device = device
        self._stream: object | None = None
        self.overflows = 0

    @classmethod
    def check(cls) -> bool:
        return _input_device_rate() is not None

    def start(self) -> None:
        if self._stream is not None:
            return

        def callback(indata: np.ndarray, _frames: int, _time: object, status: object) -> None:
            if status:
                self.overflows += 1
            mono = indata[:, 0].astype(np.float32)
            out = self._resampler.resample_chunk(mono)
            try:
                self._queue.put_nowait(np.clip(np.round(out), -32768, 32767).astype(np.int16))
            except queue.Full:  # the reader fell behind; dropping old audio beats blocking it
                self.overflows += 1

        stream = self._sd.InputStream(
            samplerate=self.device_rate,
            channels=1,
            dtype="int16",
            blocksize=self._block,
            device=self._device,
            callback=callback,
            latency="low",
        )
        stream.start()
        self._stream = stream

    def read(self, timeout_s: float = 0.1) -> np.ndarray | None:
        try:
            return self._queue.get(timeout=timeout_s)
        except queue.Empty:
            return None

    def close(self) -> None:
        stream, self._stream = self._stream, None
        if stream is not None:
            try:
                stream.stop()  # type: ignore[attr-defined]
                stream.close()  # type: ignore[attr-defined]
            except Exception:  # a device that vanished is closed anyway
                log.debug("closing input stream failed", exc_info=True)


class ArraySource(AudioSource):
    """A recording played as if it came from a microphone, in real time or as fast as asked.

    ``started_at`` is the monotonic time the first sample was "captured", so a test can convert a
    position in the recording into the wall-clock moment it was heard.
    """

    name = "recording"

    def __init__(
        self,
        samples: np.ndarray,
        sample_rate: int = SAMPLE_RATE,
        block_s: float = 0.02,
        realtime: bool = True,
    ) -> None:
        self.samples = resample(samples, sample_rate)
        self.block = max(1, int(SAMPLE_RATE * block_s))
        self.realtime = realtime
        self.position = 0
        self.started_at: float | None = None
        self._closed = threading.Event()

    @classmethod
    def check(cls) -> bool:
        return True

    def start(self) -> None:
        if self.started_at is None:
            self.started_at = time.monotonic()

    def read(self, timeout_s: float = 0.1) -> np.ndarray | None:
        if self.started_at is None:
            self.start()
        assert self.started_at is not None
        if self.finished or self._closed.is_set():
            self._closed.wait(timeout_s)
            return None
        end = min(len(self.samples), self.position + self.block)
        if self.realtime:
            # a block is available once its last sample has been "captured"
            due = self.started_at + end / SAMPLE_RATE
            delay = due - time.monotonic()
            if delay > timeout_s:
                time.sleep(timeout_s)
                return None
            if delay > 0:
                time.sleep(delay)
        block = self.samples[self.position : end]
        self.position = end
        return block

    @property
    def finished(self) -> bool:
        return self.position >= len(self.samples)

    def close(self) -> None:
        self._closed.set()


class NullSource(AudioSource):
    """No microphone: never hears anything (the app still works by keyboard)."""

    name = "none"

    def __init__(self) -> None:
        self._closed = threading.Event()

    @classmethod
    def check(cls) -> bool:
        return True

    def start(self) -> None:
        pass

    def read(self, timeout_s: float = 0.1) -> np.ndarray | None:
        self._closed.wait(timeout_s)
        return None

    def close(self) -> None:
        self._closed.set()


def open_source(prefer_null: bool = False) -> AudioSource:
    """The default microphone, else a null source (with a log notice)."""
    if not prefer_null and SounddeviceSource.check():
        try:
            return SounddeviceSource()
        except Exception:  # PortAudio may list a device it then cannot open
            log.warning("microphone listed but could not be opened", exc_info=True)
    log.warning("no microphone: voice control is off")
    return NullSource()
