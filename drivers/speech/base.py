"""The speech output interface, its real implementation, and the null and recording ones."""

from __future__ import annotations

import json
import logging
import threading
import time
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from drivers.audio_out import AudioPlayer, open_player
from drivers.errors import DriverError
from drivers.speech.earcons import EARCONS, UnknownEarcon, earcon
from drivers.speech.synth import Pyttsx3Synth, Voice

log = logging.getLogger(__name__)

MIN_RATE_WPM = 80
MAX_RATE_WPM = 450


@dataclass(frozen=True)
class Utterance:
    text: str
    t_s: float  # when it was asked for, on the monotonic clock
    duration_s: float
    played: bool = True  # False when a newer word or stop() superseded it before it started


def check_rate(rate_wpm: int) -> int:
    """A speech rate within what espeak-ng renders intelligibly (80-450 wpm), clamped."""
    if int(rate_wpm) <= 0:
        raise ValueError(f"speech rate {rate_wpm} wpm must be positive")
    return min(max(int(rate_wpm), MIN_RATE_WPM), MAX_RATE_WPM)


class SpeechOutput(ABC):
    name = "speech"
    rate_wpm: int = 175
    volume: float = 1.0
    voice: str | None = None

    @classmethod
    @abstractmethod
    def check(cls) -> bool:
        """Whether this output can run here; no side effects."""

    @abstractmethod
    def speak(self, text: str, interrupt: bool = True) -> Utterance:
        """Start speaking; a new utterance interrupts the old one. Returns once it plays."""

    @abstractmethod
    def stop(self) -> None:
        """Silence now."""

    @abstractmethod
    def wait(self, timeout_s: float | None = None) -> bool:
        """Wait until the current utterance ends."""

    def configure(
        self, rate_wpm: int | None = None, volume: float | None = None, voice: str | None = None
    ) -> None:
        """Change rate (wpm), volume (0-1) or voice for the next utterance."""
        if rate_wpm is not None:
            self.rate_wpm = check_rate(rate_wpm)
        if volume is not None:
            if not 0.0 <= float(volume) <= 1.0:
                raise ValueError(f"speech volume {volume} is outside 0-1")
            self.volume = float(volume)
        if voice is not None:
            self.voice = voice or None

    def play_earcon(self, name: str) -> float:
        """Play a short tone (see :mod:`drivers.speech.earcons`); returns its duration in s."""
        if name not in EARCONS:
            raise UnknownEarcon(f"no earcon {name!r}")
        return 0.0

    @property
    def silent(self) -> bool:
        """True where nothing reaches a loudspeaker (null sink)."""
        return True

    def close(self) -> None:
        self.stop()


class EspeakSpeech(SpeechOutput):
    """pyttsx3/espeak-ng rendered to audio, played through sounddevice or a null sink."""

    name = "espeak"

    def __init__(
        self,
        rate_wpm: int = 175,
        volume: float = 1.0,
        voice: str | None = None,
        player: AudioPlayer | None = None,
        notice: Callable[[str], None] | None = None,
    ) -> None:
        self.configure(rate_wpm, volume, voice)
        self.synth = Pyttsx3Synth(self.rate_wpm, self.volume, self.voice)
        self.player = player or open_player(notice=notice)
        self._lock = threading.Lock()
        # Bumped by stop() and by every interrupting word: a word still being rendered when a
        # newer one (or stop) arrives is dropped instead of playing late.
        self._generation = 0

    @classmethod
    def check(cls) -> bool:
        return Pyttsx3Synth.check()

    @property
    def silent(self) -> bool:
        return self.player.name == "null"

    def voices(self) -> list[Voice]:
        """espeak-ng's voices (id, name, languages) for a profile to choose from."""
        return self.synth.voices()

    def speak(self, text: str, interrupt: bool = True) -> Utterance:
        t0 = time.monotonic()
        if interrupt:
            self._generation += 1
            self.player.stop()  # the old word stops now, before the new one is rendered
        generation = self._generation
        self.synth.rate_wpm, self.synth.volume, self.synth.voice = (
            self.rate_wpm,
            self.volume,
            self.voice,
        )
        clip = self.synth.render(text)
        with self._lock:
            if generation != self._generation:
                return Utterance(text, t0, clip.duration_s, played=False)
            if not interrupt:
                self.player.wait(timeout_s=30.0)
            self.player.play(clip)
        return Utterance(text, t0, clip.duration_s)

    def play_earcon(self, name: str) -> float:
        clip = earcon(name, volume=min(1.0, 0.6 * self.volume))
        with self._lock:
            self._generation += 1
            self.player.play(clip)
        return clip.duration_s

    def stop(self) -> None:
        self._generation += 1
        self.player.stop()

    def wait(self, timeout_s: float | None = None) -> bool:
        return self.player.wait(timeout_s)

    def close(self) -> None:
        self.stop()
        self.player.close()
        self.synth.close()


class NullSpeech(SpeechOutput):
    """Speaks nothing; the last in the priority list so there is always a speech output."""

    name = "none"

    @classmethod
    def check(cls) -> bool:
        return True

    def speak(self, text: str, interrupt: bool = True) -> Utterance:
        return Utterance(text, time.monotonic(), 0.0)

    def stop(self) -> None:
        pass

    def wait(self, timeout_s: float | None = None) -> bool:
        return True


class RecordingSpeech(SpeechOutput):
    """Records what would have been spoken, as JSON lines, for tests (like Orca's dummy server).

    ``seconds_per_word`` (optional) gives each utterance a duration so pacing can be tested
    without rendering audio.
    """

    name = "recording"

    def __init__(self, stream: TextIO | Path | None = None, seconds_per_word: float = 0.0) -> None:
        self.utterances: list[Utterance] = []
        self.earcons: list[tuple[float, str]] = []
        self._stream = stream
        self.stopped = 0
        self.seconds_per_word = seconds_per_word
        self._lock = threading.Lock()

    @classmethod
    def check(cls) -> bool:
        return True

    def _write(self, record: dict[str, object]) -> None:
        line = json.dumps(record) + "\n"
        if isinstance(self._stream, Path):
            with self._stream.open("a", encoding="utf-8") as f:
                f.write(line)
        elif self._stream is not None:
            self._stream.write(line)

    def speak(self, text: str, interrupt: bool = True) -> Utterance:
        duration_s = self.seconds_per_word * max(1, len(text.split())) if text.strip() else 0.0
        u = Utterance(text, time.monotonic(), duration_s)
        with self._lock:
            self.utterances.append(u)
            self._write({"t_s": round(u.t_s, 6), "text": text, "rate_wpm": self.rate_wpm})
        return u

    def play_earcon(self, name: str) -> float:
        super().play_earcon(name)
        t = time.monotonic()
        with self._lock:
            self.earcons.append((t, name))
            self._write({"t_s": round(t, 6), "earcon": name})
        return earcon(name).duration_s

    def stop(self) -> None:
        self.stopped += 1

    def wait(self, timeout_s: float | None = None) -> bool:
        return True

    @property
    def texts(self) -> list[str]:
        return [u.text for u in self.utterances]


def _speechd_class() -> type[SpeechOutput]:
    from drivers.speech.speechd import SpeechDispatcherSpeech

    return SpeechDispatcherSpeech


def priority() -> tuple[type[SpeechOutput], ...]:
    """Speech outputs best first; the null one last so there is always one."""
    return (EspeakSpeech, _speechd_class(), NullSpeech)


PRIORITY: tuple[type[SpeechOutput], ...] = (EspeakSpeech, NullSpeech)


def open_speech(name: str | None = None, **settings: object) -> SpeechOutput:
    """The first speech output that works here (or the one named: espeak, speechd, none).

    ``settings`` are rate_wpm, volume, voice (and, for espeak, player and notice).
    """
    for cls in priority():
        if name and cls.name != name:
            continue
        if not cls.check():
            continue
        if cls is NullSpeech:
            return NullSpeech()
        try:
            return cls(**settings)  # type: ignore[call-arg]
        except DriverError as exc:
            if name:
                raise
            # Installed but would not start: say so in the log and use the next one.
            log.warning("speech output %s failed to start: %s", cls.name, exc)
    return NullSpeech()
