"""A speech output that also logs each utterance with its time (benchmarks and tests).

Each line is JSON: ``{"t_s", "text", "duration_s"}`` when an utterance starts playing (``speak``
returned; the monotonic clock, comparable across processes on Linux), and ``{"t_s", "stop":
true}`` when speech is cut off, so a reader of the log can tell what was heard to the end.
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

    def _write(self, entry: dict[str, object]) -> None:
        line = json.dumps(entry) + "\n"
        with self._lock, self.path.open("a", encoding="utf-8") as f:
            f.write(line)

    def speak(self, text: str, interrupt: bool = True) -> Utterance:
        u = self.inner.speak(text, interrupt)
        self._write(
            {
                "t_s": round(time.monotonic(), 6),
                "text": text,
                "duration_s": round(u.duration_s, 3),
                "interrupt": interrupt,
                "played": getattr(u, "played", True),
            }
        )
        return u

    def stop(self) -> None:
        self.inner.stop()
        self._write({"t_s": round(time.monotonic(), 6), "stop": True})

    def wait(self, timeout_s: float | None = None) -> bool:
        return self.inner.wait(timeout_s)

    def configure(
        self, rate_wpm: int | None = None, volume: float | None = None, voice: str | None = None
    ) -> None:
        self.inner.configure(rate_wpm, volume, voice)

    def play_earcon(self, name: str) -> float:
        return self.inner.play_earcon(name)

    @property
    def silent(self) -> bool:
        return self.inner.silent

    def close(self) -> None:
        self.inner.close()


def read_log(path: Path) -> list[dict[str, object]]:
    """The entries of a speech log (tests and benchmarks)."""
    if not path.exists():
        return []
    out = []
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.strip():
            out.append(json.loads(line))
    return out


def heard(entries: list[dict[str, object]], text: str) -> bool:
    """True when ``text`` was spoken at least once and not cut off before its end."""
    for i, e in enumerate(entries):
        if e.get("text") != text or not e.get("played", True):
            continue
        end = float(e["t_s"]) + float(e.get("duration_s", 0.0))  # type: ignore[arg-type]
        cut = any(
            float(later["t_s"]) < end - 0.05  # type: ignore[arg-type]
            and ("stop" in later or later.get("interrupt", True))
            for later in entries[i + 1 :]
        )
        if not cut:
            return True
    return False
