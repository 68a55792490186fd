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
from collections import deque
from typing import Any, BinaryIO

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
    """A recording that cannot be read (not 16-bit PCM WAV, truncated, missing, too long)."""


# Voice commands and demo microphones are minutes long; an hour of 48 kHz stereo was 2.45 GB.
MAX_RECORDING_S = 15 * 60
MIN_WAV_RATE, MAX_WAV_RATE = 4000, 384_000
MAX_WAV_CHANNELS = 8
_CHUNK_S = 2.0


def read_recording(
    path: str | os.PathLike[str], max_seconds: float = MAX_RECORDING_S
) -> np.ndarray:
    """A recording as 16 kHz mono int16: 16-bit PCM WAV at any rate (resampled with soxr,
    channels averaged), or raw 16 kHz signed 16-bit little-endian (``.raw``).

    Decoded a few seconds at a time (the memory is the 16 kHz result, not the file), regular
    files only, at most ``max_seconds`` long; a WAV cut short gives what it holds.
    """
    from drivers.files import InputFileError, open_regular, shown

    name = shown(path)
    is_raw = os.fspath(path).lower().endswith(".raw")
    max_raw = int(max_seconds * SAMPLE_RATE) * 2
    try:
        f = open_regular(path, "recording", max_raw if is_raw else None)
    except InputFileError as exc:
        raise RecordingError(str(exc)) from None
    with f:
        try:
            if is_raw:
                return np.frombuffer(f.read(max_raw) or b"", dtype="<i2")[: max_raw // 2]
            return _read_wav(f, name, max_seconds)
        except OSError as exc:
            raise RecordingError(f"{name}: {exc.strerror or exc}") from None
        except (wave.Error, EOFError, ValueError) as exc:
            raise RecordingError(f"{name} is not a WAV file: {exc}") from None
        except RuntimeError:  # the standard library's chunk reader, on a chunk past the end
            raise RecordingError(f"{name} is not a WAV file: a chunk runs past its end") from None


def _read_wav(f: BinaryIO, name: str, max_seconds: float) -> np.ndarray:
    import soxr

    with wave.open(f, "rb") as w:
        width, rate, channels = w.getsampwidth(), w.getframerate(), w.getnchannels()
        if width != 2:
            raise RecordingError(f"{name}: only 16-bit PCM WAV is supported")
        if not MIN_WAV_RATE <= rate <= MAX_WAV_RATE:
            raise RecordingError(
                f"{name}: a sample rate of {rate} Hz is outside {MIN_WAV_RATE}-{MAX_WAV_RATE}"
            )
        if not 1 <= channels <= MAX_WAV_CHANNELS:
            raise RecordingError(f"{name}: {channels} channels (1-{MAX_WAV_CHANNELS} are read)")
        frames = w.getnframes()
        if frames > max_seconds * rate:
            raise RecordingError(
                f"{name} is {frames / rate / 60:.1f} minutes long, over the "
                f"{max_seconds / 60:g}-minute limit for a recording"
            )
        stream = None if rate == SAMPLE_RATE else soxr.ResampleStream(rate, SAMPLE_RATE, 1)
        chunk = max(1, int(rate * _CHUNK_S))
        parts: list[np.ndarray] = []
        remaining = frames
        while remaining > 0:
            raw = w.readframes(min(chunk, remaining))
            whole = len(raw) // (2 * channels) * 2 * channels  # a file cut mid-frame
            if whole == 0:
                break  # the header promised more than the file holds
            remaining -= whole // (2 * channels)
            block = np.frombuffer(raw[:whole], dtype="<i2")
            if channels > 1:
                block = block.reshape(-1, channels).mean(axis=1).astype(np.int16)
            parts.append(_resampled_chunk(stream, block, last=False))
        if stream is not None:
            parts.append(_resampled_chunk(stream, np.zeros(0, np.int16), last=True))
    return np.concatenate(parts) if parts else np.zeros(0, np.int16)


def _resampled_chunk(stream: object, block: np.ndarray, last: bool) -> np.ndarray:
    if stream is None:
        return np.asarray(block, dtype=np.int16)
    out = stream.resample_chunk(block.astype(np.float32), last=last)  # type: ignore[attr-defined]
    return np.clip(np.round(out), -32768, 32767).astype(np.int16)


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


class SampleRateChanged(DriverError):
    """The input device delivers frames at another rate than its stream was opened with.

    The audio since the change is garbage (a 48 kHz device read as 16 kHz is speech three times
    slower and lower); ``start()`` after ``close()`` reopens the stream at the new rate.
    """

    def __init__(self, opened_hz: int, measured_hz: float) -> None:
        super().__init__(
            f"the microphone's rate changed: opened at {opened_hz} Hz, "
            f"frames arrive at {measured_hz:.0f} Hz"
        )
        self.opened_hz = opened_hz
        self.measured_hz = measured_hz


STANDARD_RATES = (8000, 11025, 16000, 22050, 32000, 44100, 48000, 88200, 96000)


class RateWatch:
    """Whether frames arrive at the rate a stream was opened with, per second of wall clock.

    A device whose rate changes under an open stream does not always fail: its frames just come
    faster or slower. Blocks are timed by their capture time (PortAudio's ADC time, else their
    arrival in the callback); over ``window_s``
    the frames per second must stay within ``tolerance`` of the opened rate (44.1 against
    48 kHz is 8%), and a mismatch counts only once it has lasted ``persist_s``: a callback held
    up by a busy machine arrives late and its successors early, which evens out at once, while
    a new rate stays. The first ``settle_s`` after opening are not judged (streams start in
    bursts).
    """

    def __init__(
        self,
        opened_hz: int,
        window_s: float = 1.0,
        tolerance: float = 0.05,
        persist_s: float = 0.2,
        settle_s: float = 0.2,
    ) -> None:
        self.opened_hz = opened_hz
        self.window_s = window_s
        self.tolerance = tolerance
        self.persist_s = persist_s
        self.settle_s = settle_s
        self._blocks: deque[tuple[float, int]] = deque()
        self._opened_at: float | None = None
        self._wrong_since: float | None = None

    def push(self, frames: int, now: float) -> float | None:
        """One block of ``frames`` arrived at ``now`` (monotonic s); the measured rate if wrong."""
        if self._opened_at is None:
            self._opened_at = now
        if now - self._opened_at < self.settle_s:
            return None
        self._blocks.append((now, frames))
        while len(self._blocks) > 2 and now - self._blocks[1][0] >= self.window_s:
            self._blocks.popleft()
        span = now - self._blocks[0][0]
        if span < self.window_s:
            return None
        # frames after the first block arrived during the span
        measured = sum(n for _t, n in list(self._blocks)[1:]) / span
        if abs(measured - self.opened_hz) <= self.tolerance * self.opened_hz:
            self._wrong_since = None
            return None
        if self._wrong_since is None:
            self._wrong_since = now
        return measured if now - self._wrong_since >= self.persist_s else None


def nearest_standard_rate(hz: float) -> int:
    return min(STANDARD_RATES, key=lambda r: abs(r - hz))


class SounddeviceSource(AudioSource):
    """The default input device at its own rate, resampled to 16 kHz in the capture callback.

    ``backend`` is the sounddevice module (None: the real one); tests pass a simulated device.
    A device that changes its rate under the open stream is noticed (:class:`RateWatch`):
    :meth:`read` raises :class:`SampleRateChanged` once, and the next :meth:`start` opens the
    stream at the rate the frames came at (or the device's new default rate).
    """

    name = "sounddevice"

    def __init__(
        self, block_s: float = 0.02, device: int | str | None = None, backend: Any = None
    ) -> None:
        try:
            if backend is None:
                import sounddevice

                backend = sounddevice
            import soxr
        except (ImportError, OSError) as exc:
            raise MissingDriverDependency(
                "sounddevice and soxr are needed for a microphone"
            ) from exc
        self._sd = backend
        self._soxr = soxr
        self._block_s = block_s
        self._device = device
        self._queue: queue.Queue[np.ndarray] = queue.Queue(maxsize=500)
        self._stream: object | None = None
        self.overflows = 0
        self._measured_hz: float | None = None  # set by the callback when the rate is wrong
        self._open_at(self._default_rate())

    def _default_rate(self) -> int:
        info = self._sd.query_devices(self._device, kind="input")
        return int(info["default_samplerate"])

    def _open_at(self, rate: int) -> None:
        self.device_rate = rate
        self._resampler = self._soxr.ResampleStream(rate, SAMPLE_RATE, 1, dtype="float32")
        self._block = max(1, int(rate * self._block_s))
        self._watch = RateWatch(rate)

    @classmethod
    def check(cls) -> bool:
        return _input_device_rate() is not None

    def start(self) -> None:
        if self._stream is not None:
            return
        if self._measured_hz is not None:
            # the device changed its rate: open at the one its frames came at, unless the
            # device now says another one itself
            measured, self._measured_hz = self._measured_hz, None
            default = self._default_rate()
            rate = default if default != self.device_rate else nearest_standard_rate(measured)
            self._open_at(rate)
            while not self._queue.empty():  # audio from before the reopen is garbage
                self._queue.get_nowait()
        watch = self._watch

        clock: list[bool] = []  # [True] once the stream gives capture times, [False] if not

        def callback(indata: np.ndarray, frames: int, times: object, status: object) -> None:
            if status:
                self.overflows += 1
            if self._measured_hz is not None:
                return  # garbage until the stream is reopened
            # PortAudio's capture time of the block, where the host gives one: a callback
            # held up (the machine busy, the interpreter lock taken) then does not look like
            # a slower device; else the time the block arrived
            captured = float(getattr(times, "inputBufferAdcTime", 0.0) or 0.0)
            if not clock:
                clock.append(captured > 0)
            measured = watch.push(frames, captured if clock[0] else time.monotonic())
            if measured is not None:
                self._measured_hz = measured
                return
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
        if self._measured_hz is not None and self._stream is not None:
            raise SampleRateChanged(self.device_rate, self._measured_hz)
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
