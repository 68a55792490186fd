"""`fingereye demo` hearing a spoken command from a recording played as its microphone.

Machines without a sound card (CI, this one) cannot give the demo a microphone; the hidden
``--microphone-wav`` plays a recording in real time in its place so the whole app — TUI, glove,
speech and the voice decoder's own process — runs as a user's would (benchmarks.demo_memory
measures its memory this way).
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
import time
from pathlib import Path

import numpy as np
import pexpect

from drivers.audio_in import quiet_room, read_recording, write_recording
from tests.conftest import DATA

ROOT = Path(__file__).resolve().parents[2]
THREE = sorted((DATA / "speech" / "commands" / "three").glob("*.wav"))[0]


def _said_every(src: Path, dst: Path, seconds: float, times: int) -> None:
    """``src`` said ``times`` times, ``seconds`` of quiet room before each."""
    write_recording(dst, np.concatenate([quiet_room(seconds), read_recording(src)] * times))


def _spoken(log: Path) -> list[str]:
    if not log.exists():
        return []
    lines = log.read_text(encoding="utf-8").splitlines()
    entries = [json.loads(line) for line in lines if line.strip()]
    return [e["text"] for e in entries if "text" in e]  # not the "speech stopped" entries


def test_the_demo_acts_on_a_spoken_number_and_confirms_it(tmp_path: Path) -> None:
    mic = tmp_path / "mic.wav"
    # The app does not take a command (other than "stop") while it is speaking, so that it never
    # acts on its own voice: the first "three" may fall on "page ready", said after the page's
    # OCR, whose time depends on the machine's load. The app is silent after that.
    _said_every(THREE, mic, 6.0, times=3)
    log = tmp_path / "speech.log"
    env = {**os.environ, "FINGEREYE_HOME": str(tmp_path / "home"), "TERM": "xterm-256color"}
    args = ["-m", "app", "demo", "--always-listening", "--microphone-wav", str(mic)]
    child = pexpect.spawn(
        sys.executable,
        [*args, "--speech-log", str(log)],
        cwd=str(ROOT),
        env=env,
        dimensions=(40, 100),
        timeout=30,
    )
    try:
        deadline = time.monotonic() + 45
        while time.monotonic() < deadline and not _confirmed(_spoken(log)):
            with contextlib.suppress(pexpect.TIMEOUT):
                child.read_nonblocking(65536, timeout=0.2)
        said = _spoken(log)
    finally:
        child.sendcontrol("q")
        with contextlib.suppress(pexpect.TIMEOUT, pexpect.EOF):
            child.expect(pexpect.EOF, timeout=10)
        child.close(force=True)
    assert "Level 3." in said, said
    # the level is a tenth of the limit per step and said in milliamps right after (a tracking
    # notice of the simulated finger, "drifting below the line", may come between)
    after = said[said.index("Level 3.") + 1 :][:3]
    current = [s for s in after if s.startswith("intensity ")]
    assert current and current[0].endswith("milliamps"), said


def _confirmed(said: list[str]) -> bool:
    """ "Level 3." said, and the intensity in milliamps after it."""
    if "Level 3." not in said:
        return False
    return any(s.startswith("intensity ") for s in said[said.index("Level 3.") + 1 :])
