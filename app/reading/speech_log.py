"""A speech output that also logs each utterance with its time (benchmarks and tests).

The time written is the monotonic clock when the utterance started playing (``speak`` returned),
which is comparable across processes on Linux.
"""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

from drivers.speech.base import SpeechOutput, Utterance


class LoggedSpeech(SpeechOutput):
    name = "logged"

    def __init__(self, inner: SpeechOutput, path: Path) -> None:
        self.inner = inner
        self.path = path
        self._lock = threading.Lock()

    @classmethod
    def check(cls) -> bool:
        return True

    def speak(self, text: str, interrupt: bool = True) -> Utterance:
        u = self.inner.speak(text, interrupt)
        line = json.dumps({"t_s": round(time.monotonic(), 6), "text": text}) + "\n"
        with self._lock, self.path.open("a", encoding="utf-8") as f:
            f.write(line)
        return u

    def stop(self) -> None:
        self.inner.stop()

    def wait(self, timeout_s: float | None = None) -> bool:
        return self.inner.wait(timeout_s)

    def close(self) -> None:
        self.inner.close()
