"""`--speech-wav DIR`: what the app says, written as WAV files to check by ear."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
import wave
from pathlib import Path

import pytest

from tests.cli_helpers import fingereye


@pytest.mark.skipif(shutil.which("espeak-ng") is None, reason="espeak-ng is not installed")
def test_the_plain_mode_writes_what_it_says_as_wav_files(tmp_path: Path) -> None:
    out = tmp_path / "said"
    proc = subprocess.Popen(
        [sys.executable, "-m", "app", "--home", str(tmp_path), "tui", "--plain", "--no-speech",
         "--no-voice", "--speech-wav", str(out)],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "OMP_THREAD_LIMIT": "1"},
    )  # fmt: skip
    assert proc.stdout is not None and proc.stdin is not None
    assert proc.stdout.readline().startswith("Finger-Eye, plain mode.")
    time.sleep(1.0)  # the welcome said before the next command
    proc.stdin.write("quit\n")
    proc.stdin.flush()
    assert proc.wait(timeout=90) == 0
    index = [json.loads(line) for line in (out / "index.jsonl").read_text().splitlines()]
    texts = [e["text"] for e in index]
    assert texts[0].startswith("Finger-Eye, plain mode.")
    assert texts[-1] == "goodbye"
    for entry in index:
        with wave.open(str(out / entry["file"])) as w:
            seconds = w.getnframes() / w.getframerate()
        assert seconds > 0.2  # speech, not an empty file
    assert "--speech-wav" in fingereye("tui", "--help").out
    assert "--speech-log" in fingereye("tui", "--help").out
