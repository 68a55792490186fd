"""Playing rendered audio through sounddevice (PortAudio), or a null sink where no device exists."""

from __future__ import annotations

import logging
import threading
import time
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class AudioClip:
    """Mono 16-bit audio."""

    samples: np.ndarray  # int16, mono
    sample_rate: int

    @property
    def duration_s(self) -> float:
        return len(self.samples) / self.sample_rate if self.sample_rate else 0.0


NO_AUDIO_NOTICE = "No sound device found: speech and earcons go to a silent sink."


class AudioPlayer(ABC):
    name = "audio"
    # Monotonic time the current clip's first samples went to the device (None before that).
    first_audio_t_s: float | None = None

    @classmethod
    @abstractmethod
    def check(cls) -> bool:
        """Whether this player can run here; no side effects."""

    @abstractmethod
    def play(self, clip: AudioClip) -> None:
        """Start playing, interrupting whatever plays; returns at once."""

    @abstractmethod
    def stop(self) -> None:
        """Stop playing now."""

    @abstractmethod
    def wait(self, timeout_s: float | None = None) -> bool:
        """Wait until playback ends; True if it ended."""

    def close(self) -> None:
        self.stop()


def _output_device_available() -> bool:
    try:
        import sounddevice as sd
    except (ImportError, OSError):
        return False
    try:
        sd.query_devices(kind="output")
    except Exception:  # PortAudio raises its own error types when there is no device
        return False
    return True


class SounddevicePlayer(AudioPlayer):
    """Playback on the default output device; ``play`` interrupts the previous clip."""

    name = "sounddevice"

    def __init__(self) -> None:
        import sounddevice as sd

        self._sd = sd
        self._lock = threading.Lock()
        self._done = threading.Event()
        self._done.set()
        self._stream: object | None = None

    @classmethod
    def check(cls) -> bool:
        return _output_device_available()

    def play(self, clip: AudioClip) -> None:
        sd = self._sd
        data = clip.samples.astype(np.int16).reshape(-1, 1)
        position = 0
        done = threading.Event()

        def callback(outdata: np.ndarray, frames: int, _time: object, _status: object) -> None:
            nonlocal position
            if position == 0:
                self.first_audio_t_s = time.monotonic()
            chunk = data[position : position + frames]
            outdata[: len(chunk)] = chunk
            outdata[len(chunk) :] = 0
            position += frames
            if position >= len(data):
                raise sd.CallbackStop

        with self._lock:
            self._stop_locked()
            self.first_audio_t_s = None
            stream = sd.OutputStream(
                samplerate=clip.sample_rate,
                channels=1,
                dtype="int16",
                callback=callback,
                finished_callback=done.set,
                latency="low",
            )
            self._stream = stream
            self._done = done
            stream.start()

    def _stop_locked(self) -> None:
        stream = self._stream
        if stream is not None:
            try:
                stream.abort()  # type: ignore[attr-defined]
                stream.close()  # type: ignore[attr-defined]
            except Exception:  # a stream the device already dropped is stopped anyway
                log.debug("closing audio stream failed", exc_info=True)
            self._stream = None
        self._done.set()

    def stop(self) -> None:
        with self._lock:
            self._stop_locked()

    def wait(self, timeout_s: float | None = None) -> bool:
        return self._done.wait(timeout_s)


class NullPlayer(AudioPlayer):
    """Where no sound card exists: plays nothing, but keeps real time so pacing stays right."""

    name = "null"

    def __init__(self) -> None:
        self._timer: threading.Timer | None = None
        self._done = threading.Event()
        self._done.set()
        self.played: list[AudioClip] = []

    @classmethod
    def check(cls) -> bool:
        return True

    def play(self, clip: AudioClip) -> None:
        self.stop()
        self.played.append(clip)
        self.first_audio_t_s = time.monotonic()
        self._done = threading.Event()
        self._timer = threading.Timer(clip.duration_s, self._done.set)
        self._timer.daemon = True
        self._timer.start()

    def stop(self) -> None:
        if self._timer is not None:
            self._timer.cancel()
        self._done.set()

    def wait(self, timeout_s: float | None = None) -> bool:
        return self._done.wait(timeout_s)


_notice_given = False


def open_player(
    prefer_null: bool = False, notice: Callable[[str], None] | None = None
) -> AudioPlayer:
    """The sound card's player, else a null sink.

    Args:
        prefer_null: use the null sink even where a sound card exists.
        notice: told :data:`NO_AUDIO_NOTICE` once per process when there is no sound card
            (it is logged either way), so the user hears or reads one clear message, not many.
    """
    global _notice_given
    if not prefer_null and SounddevicePlayer.check():
        try:
            return SounddevicePlayer()
        except Exception:  # PortAudio may list a device it then cannot open
            log.warning("sound device listed but could not be opened", exc_info=True)
    if not prefer_null and not _notice_given:
        log.warning("no audio output device: speech goes to a null sink")
        _notice_given = True
        if notice is not None:
            notice(NO_AUDIO_NOTICE)
    return NullPlayer()
