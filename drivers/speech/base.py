"""The speech output interface, its real implementation, and the null and recording ones."""

from __future__ import annotations

import json
import threading
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from drivers.audio_out import AudioPlayer, open_player
from drivers.speech.synth import Pyttsx3Synth


@dataclass(frozen=True)
class Utterance:
    text: str
    t_s: float  # when it was asked for, on the monotonic clock
    duration_s: float


class SpeechOutput(ABC):
    name = "speech"

    @classmethod
    @abstractmethod
    def check(cls) -> bool:
        """Whether this output can run here; no side effects."""

    @abstractmethod
    def speak(self, text: str, interrupt: bool = True) -> Utterance:
        """Start speaking; a new utterance interrupts the old one. Returns at once."""

    @abstractmethod
    def stop(self) -> None:
        """Silence now."""

    @abstractmethod
    def wait(self, timeout_s: float | None = None) -> bool:
        """Wait until the current utterance ends."""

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
    ) -> None:
        self.synth = Pyttsx3Synth(rate_wpm, volume, voice)
        self.player = player or open_player()
        self._lock = threading.Lock()

    @classmethod
    def check(cls) -> bool:
        return Pyttsx3Synth.check()

    def speak(self, text: str, interrupt: bool = True) -> Utterance:
        t0 = time.monotonic()
        if interrupt:
            self.player.stop()
        clip = self.synth.render(text)
        with self._lock:
            if not interrupt:
                self.player.wait()
            self.player.play(clip)
        return Utterance(text, t0, clip.duration_s)

    def stop(self) -> None:
        self.player.stop()

    def wait(self, timeout_s: float | None = None) -> bool:
        return self.player.wait(timeout_s)

    def close(self) -> None:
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
    """Records what would have been spoken, as JSON lines, for tests (like Orca's dummy server)."""

    name = "recording"

    def __init__(self, stream: TextIO | Path | None = None) -> None:
        self.utterances: list[Utterance] = []
        self._stream = stream
        self.stopped = 0

    @classmethod
    def check(cls) -> bool:
        return True

    def speak(self, text: str, interrupt: bool = True) -> Utterance:
        u = Utterance(text, time.monotonic(), 0.0)
        self.utterances.append(u)
        line = json.dumps({"t_s": round(u.t_s, 6), "text": text}) + "\n"
        if isinstance(self._stream, Path):
            with self._stream.open("a", encoding="utf-8") as f:
                f.write(line)
        elif self._stream is not None:
            self._stream.write(line)
        return u

    def stop(self) -> None:
        self.stopped += 1

    def wait(self, timeout_s: float | None = None) -> bool:
        return True

    @property
    def texts(self) -> list[str]:
        return [u.text for u in self.utterances]


PRIORITY: tuple[type[SpeechOutput], ...] = (EspeakSpeech, NullSpeech)


def open_speech(name: str | None = None, **settings: object) -> SpeechOutput:
    """The first speech output that works here (or the one named)."""
    for cls in PRIORITY:
        if name and cls.name != name:
            continue
        if cls.check():
            return cls(**settings) if cls is EspeakSpeech else cls()  # type: ignore[arg-type]
    return NullSpeech()
