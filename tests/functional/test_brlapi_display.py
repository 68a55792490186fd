"""A refreshable braille display through a real BRLTTY: the engine finds it and mirrors words.

The test starts its own ``brltty`` with the TTY braille driver drawing the braille window on a
pseudo-terminal and its BrlAPI server on a private host number, so no device is needed. What the
display shows is read back from that terminal: the reader's view, not the driver's idea of it.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from app.braille import BrailleTranslator
from app.reading.backend import ReadingMode, Tracking
from app.reading.engine import READ_TO_ME, ReadingSources, open_reading
from app.reading.outputs import open_outputs
from app.reading.page import FrameSources
from app.reading.profiles import TuiProfile
from drivers.braille_out.base import RecordingBraille
from drivers.cells import to_unicode
from drivers.speech.base import RecordingSpeech
from tests.conftest import SCANS

brlapi = pytest.importorskip("brlapi", reason="Debian's python3-brlapi is not installed")
SOCKET_DIR = Path("/var/lib/BrlAPI")
HOST = 47


class Terminal:
    """The pseudo-terminal brltty's TTY driver draws the braille window on."""

    def __init__(self) -> None:
        self.master, self.slave = os.openpty()
        os.set_blocking(self.master, False)
        self.seen = b""

    def read(self) -> str:
        while True:
            try:
                chunk = os.read(self.master, 65536)
            except (BlockingIOError, OSError):
                break
            if not chunk:
                break
            self.seen += chunk
        return self.seen.decode("utf-8", "replace")


@pytest.fixture
def brltty(monkeypatch: pytest.MonkeyPatch) -> Iterator[Terminal]:
    exe = shutil.which("brltty") or shutil.which("brltty", path="/usr/sbin:/sbin")
    if exe is None:
        pytest.skip("brltty is not installed (packaging/install-deps.sh installs it)")
    if not os.access(SOCKET_DIR if SOCKET_DIR.exists() else SOCKET_DIR.parent, os.W_OK):
        pytest.skip(f"brltty cannot create its BrlAPI socket in {SOCKET_DIR} here")
    term = Terminal()
    pty = os.ttyname(term.slave)
    proc = subprocess.Popen(
        [exe, "-n", "-e", "-q", "-b", "tt", "-d", pty, "-x", "no", "-s", "no",
         "-A", f"auth=none,host=:{HOST}"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )  # fmt: skip
    sock = SOCKET_DIR / str(HOST)
    deadline = time.monotonic() + 10
    while not sock.exists():
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            pytest.skip("brltty did not start its BrlAPI server here")
        time.sleep(0.05)
    monkeypatch.setenv("BRLAPI_HOST", f":{HOST}")
    try:
        yield term
    finally:
        proc.terminate()
        try:
            proc.wait(5)
        except subprocess.TimeoutExpired:
            proc.kill()
        os.close(term.master)
        os.close(term.slave)


def test_the_display_brltty_drives_mirrors_each_word_whole(brltty: Terminal) -> None:
    glove, speech = RecordingBraille(cells_at_once=1), RecordingSpeech()
    outputs = open_outputs(glove, speech, mode="braille")
    assert outputs.display is not None, "the engine did not find the display brltty drives"
    profile = TuiProfile("reader", output_mode=ReadingMode.BRAILLE, reading_speed_wpm=120)
    reading = open_reading(
        profile,
        ReadingSources(FrameSources(page=SCANS / "phototest.tif"), reading=READ_TO_ME),
        outputs=outputs,
    )
    stop = threading.Event()
    thread = threading.Thread(target=reading.backend.run, args=(stop,), daemon=True)
    thread.start()
    try:
        reading.backend.load()
        reading.backend.start()
        words = BrailleTranslator().translate("This is a lot of 12").words
        deadline = time.monotonic() + 30
        shown = ""
        while to_unicode(words[5].cells) not in shown:
            assert time.monotonic() < deadline, f"the display never showed '12': {shown[-200:]!r}"
            time.sleep(0.05)
            shown = brltty.read()
        # Each word whole on the display, with its in-context signs (capital, number).
        for word in words:
            assert to_unicode(word.cells) in shown
        assert reading.backend.state().tracking is not Tracking.FAILED
    finally:
        stop.set()
        thread.join(10)
        reading.close()
