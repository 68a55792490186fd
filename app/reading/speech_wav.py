"""A speech output that also writes every utterance as a WAV file, for a check by ear.

``fingereye tui --speech-wav DIR`` keeps what the app said: ``DIR/0001.wav``, ``0002.wav`` ... in
the order spoken, rendered by espeak-ng (``espeak-ng -w``), and ``DIR/index.jsonl`` with each
file's time (monotonic, as ``--speech-log``) and text. Rendering runs on a thread of its own, so
neither the interface nor the reading waits for it.
"""

from __future__ import annotations

import json
import logging
import queue
import shutil
import subprocess
import threading
import time
from pathlib import Path

from app.errors import BadInput
from drivers.speech.base import SpeechOutput, Utterance

log = logging.getLogger(__name__)

ESPEAK = "espeak-ng"
RENDER_TIMEOUT_S = 20.0


class WavSpeech(SpeechOutput):
    name = "wav"

    def __init__(self, inner: SpeechOutput, directory: Path, rate_wpm: int = 175) -> None:
        exe = shutil.which(ESPEAK)
        if exe is None:
            raise BadInput("--speech-wav needs espeak-ng (packaging/install-deps.sh installs it)")
        try:
            directory.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise BadInput(f"--speech-wav {directory}: {exc.strerror}") from None
        self.inner = inner
        self.directory = directory
        self.rate_wpm = rate_wpm
        self._exe = exe
        self._count = 0
        self._lock = threading.Lock()
        self._todo: queue.Queue[tuple[Path, str] | None] = queue.Queue()
        self._thread = threading.Thread(target=self._render, name="speech-wav", daemon=True)
        self._thread.start()

    @classmethod
    def check(cls) -> bool:
        return shutil.which(ESPEAK) is not None

    def speak(self, text: str, interrupt: bool = True) -> Utterance:
        u = self.inner.speak(text, interrupt)
        with self._lock:
            self._count += 1
            path = self.directory / f"{self._count:04d}.wav"
            entry = {"t_s": round(time.monotonic(), 6), "file": path.name, "text": text}
            with (self.directory / "index.jsonl").open("a", encoding="utf-8") as f:
                f.write(json.dumps(entry) + "\n")
        self._todo.put((path, text))
        return u

    def _render(self) -> None:
        while True:
            item = self._todo.get()
            if item is None:
                return
            path, text = item
            try:
                subprocess.run(
                    [self._exe, "-s", str(self.rate_wpm), "-w", str(path), "--", text],
                    check=True,
                    capture_output=True,
                    timeout=RENDER_TIMEOUT_S,
                )
            except (OSError, subprocess.SubprocessError) as exc:
                log.warning("speech-wav: %s not written: %s", path.name, exc)

    def stop(self) -> None:
        self.inner.stop()

    def wait(self, timeout_s: float | None = None) -> bool:
        return self.inner.wait(timeout_s)

    def play_earcon(self, name: str) -> float:
        return self.inner.play_earcon(name)

    def configure(
        self, rate_wpm: int | None = None, volume: float | None = None, voice: str | None = None
    ) -> None:
        self.inner.configure(rate_wpm, volume, voice)
        if rate_wpm is not None:
            self.rate_wpm = rate_wpm

    def close(self) -> None:
        self._todo.put(None)
        self._thread.join(timeout=RENDER_TIMEOUT_S)
        self.inner.close()
