"""speech-dispatcher (the Linux screen readers' speech server) as an optional speech output.

Used where Debian's python3-speechd and the speech-dispatcher daemon are installed, so Finger-Eye
speaks with the voice and synthesizer the user already set up for Orca or Fenrir. Rates and
volumes are mapped onto SSIP's -100..100 scales.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import shutil
import threading
import time
from pathlib import Path
from typing import Any

from drivers.errors import MissingDriverDependency
from drivers.speech.base import MAX_RATE_WPM, MIN_RATE_WPM, SpeechOutput, Utterance


def ssip_rate(rate_wpm: int) -> int:
    """wpm (80-450, espeak-ng's range) to SSIP's -100..100 rate, linearly."""
    span = MAX_RATE_WPM - MIN_RATE_WPM
    value = round(-100 + 200 * (int(rate_wpm) - MIN_RATE_WPM) / span)
    return max(-100, min(100, value))


def ssip_volume(volume: float) -> int:
    return max(-100, min(100, round(-100 + 200 * float(volume))))


def _socket_path() -> Path:
    runtime = os.environ.get("XDG_RUNTIME_DIR") or f"/run/user/{os.getuid()}"
    return Path(runtime) / "speech-dispatcher" / "speechd.sock"


class SpeechDispatcherSpeech(SpeechOutput):
    """Speech through speech-dispatcher's SSIP client (python3-speechd)."""

    name = "speechd"

    def __init__(
        self,
        rate_wpm: int = 175,
        volume: float = 1.0,
        voice: str | None = None,
        client: Any | None = None,
        **_ignored: object,  # espeak-only settings (player, notice) passed by open_speech
    ) -> None:
        self._speechd: Any = None
        if client is None:
            try:
                self._speechd = importlib.import_module("speechd")
                client = self._speechd.SSIPClient("fingereye")
            except ImportError as exc:
                raise MissingDriverDependency("python3-speechd is not installed") from exc
            except Exception as exc:  # SSIP raises its own SpawnError/SSIPError types
                raise MissingDriverDependency(f"speech-dispatcher did not answer: {exc}") from exc
        self._client = client
        self._done = threading.Event()
        self._done.set()
        self._applied: tuple[int, float, str | None] | None = None
        self.configure(rate_wpm, volume, voice)

    @classmethod
    def check(cls) -> bool:
        if importlib.util.find_spec("speechd") is None:
            return False
        # A running daemon, or one the client can autospawn; probing it would have side effects.
        return _socket_path().exists() or shutil.which("speech-dispatcher") is not None

    @property
    def silent(self) -> bool:
        return False

    def _apply(self) -> None:
        settings = (self.rate_wpm, self.volume, self.voice)
        if settings == self._applied:
            return
        self._client.set_rate(ssip_rate(self.rate_wpm))
        self._client.set_volume(ssip_volume(self.volume))
        if self.voice:
            self._client.set_synthesis_voice(self.voice)
        self._applied = settings

    def _on_event(self, *_args: object, **_kwargs: object) -> None:
        self._done.set()

    def speak(self, text: str, interrupt: bool = True) -> Utterance:
        t0 = time.monotonic()
        if interrupt or not self._done.wait(30.0):
            self._client.cancel()
        self._apply()
        self._done = threading.Event()
        kinds = None
        if self._speechd is not None:
            kinds = (self._speechd.CallbackType.END, self._speechd.CallbackType.CANCEL)
        self._client.speak(text, callback=self._on_event, event_types=kinds)
        # speech-dispatcher does not say how long the audio is; estimate it from the rate.
        words = max(1, len(text.split()))
        return Utterance(text, t0, 60.0 * words / self.rate_wpm)

    def stop(self) -> None:
        self._client.cancel()
        self._done.set()

    def wait(self, timeout_s: float | None = None) -> bool:
        return self._done.wait(timeout_s)

    def close(self) -> None:
        self.stop()
        self._client.close()
