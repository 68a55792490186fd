"""The TUI in a real terminal: the cursor a screen reader follows, NO_COLOR, no-terminal runs."""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pexpect
import pytest

from tests.cli_helpers import fingereye

ROOT = Path(__file__).resolve().parents[2]
needs_tmux = pytest.mark.skipif(shutil.which("tmux") is None, reason="tmux is not installed")


def eventually(check: Callable[[], bool], what: str, timeout_s: float = 8.0) -> None:
    """Poll until ``check()`` holds: a shared, loaded machine redraws when it can."""
    deadline = time.monotonic() + timeout_s
    while not check():
        if time.monotonic() > deadline:
            raise AssertionError(f"never happened: {what}")
        time.sleep(0.1)


def _spoken(log: Path) -> list[str]:
    if not log.exists():
        return []
    entries = [json.loads(line) for line in log.read_text(encoding="utf-8").splitlines()]
    return [e["text"] for e in entries if "text" in e]  # not the "speech stopped" entries


def _first_utterance(log: Path, timeout_s: float = 20.0) -> dict[str, object]:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if log.exists() and log.read_text(encoding="utf-8").strip():
            return json.loads(log.read_text(encoding="utf-8").splitlines()[0])
        time.sleep(0.05)
    raise AssertionError("the TUI never spoke")


class Tmux:
    def __init__(self, socket: str) -> None:
        self.socket = socket

    def run(self, *args: str) -> str:
        out = subprocess.run(
            ["tmux", "-S", self.socket, *args], capture_output=True, text=True, timeout=10
        )
        return out.stdout

    def cursor(self) -> tuple[int, int, bool]:
        x, y, flag = self.run(
            "display", "-p", "-t", "t", "#{cursor_x} #{cursor_y} #{cursor_flag}"
        ).split()
        return int(x), int(y), flag == "1"

    def lines(self) -> list[str]:
        return self.run("capture-pane", "-p", "-t", "t").splitlines()

    def text_at_cursor(self, width: int = 20) -> str:
        x, y, _ = self.cursor()
        return self.lines()[y][x : x + width]

    def keys(self, *keys: str) -> None:
        for key in keys:  # one at a time, as typed: a burst can outrun a loaded machine
            self.run("send-keys", "-t", "t", key)
            time.sleep(0.15)


@pytest.fixture
def tmux_tui(tmp_path: Path) -> Iterator[tuple[Tmux, Path]]:
    log = tmp_path / "speech.jsonl"
    tmux = Tmux(str(tmp_path / "tmux.sock"))  # a private server, its socket gone with tmp_path
    # tmux sizes a detached session after starting its command: wait so the app starts at 100x40.
    command = (
        f"sleep 0.5; cd {ROOT} && FINGEREYE_HOME={tmp_path} {sys.executable} -m app tui "
        f"--no-speech --speech-log {log}"
    )
    tmux.run("new-session", "-d", "-s", "t", "-x", "100", "-y", "40", command)
    try:
        _first_utterance(log)
        # The layout settles once the page is read (the dot diagram takes its height then).
        eventually(lambda: "page ready, 60 words" in _spoken(log), "the page was read", 30)
        eventually(lambda: "Play" in tmux.text_at_cursor(8), "the cursor on Play")
        yield tmux, log
    finally:
        tmux.run("kill-server")


@needs_tmux
def test_the_real_cursor_is_visible_and_follows_focus(tmux_tui: tuple[Tmux, Path]) -> None:
    tmux, _log = tmux_tui
    x, y, visible = tmux.cursor()
    assert visible
    assert "Play" in tmux.text_at_cursor(8)
    tmux.keys("Tab")
    eventually(lambda: "Repeat" in tmux.text_at_cursor(10), "the cursor on Repeat")
    assert tmux.cursor()[1] == y and tmux.cursor()[0] > x  # along the row of buttons
    tmux.keys("Down", "Down", "Down", "Down", "Down")  # spell, previous, next, next line, mode
    eventually(lambda: tmux.text_at_cursor(16) == "▶ Mode: braille ", "the cursor on Mode")
    tmux.keys("F3")
    eventually(lambda: "default, in use" in tmux.text_at_cursor(20), "the cursor on a profile")
    assert tmux.cursor()[2]


@needs_tmux
def test_keys_in_a_real_terminal_change_the_screen_and_are_spoken(
    tmux_tui: tuple[Tmux, Path],
) -> None:
    tmux, log = tmux_tui
    tmux.keys("Tab", "Tab", "Tab", "Tab", "Tab", "Tab", "Tab", "Tab")  # Intensity
    eventually(lambda: "Intensity" in tmux.text_at_cursor(12), "the cursor on Intensity")
    tmux.keys("Right")  # the device's default profile starts at 1.5 mA
    eventually(lambda: any("Intensity: 2 mA" in line for line in tmux.lines()), "2 mA on screen")
    tmux.keys("C-x")
    eventually(
        lambda: any("STOPPED: stimulation off" in line for line in tmux.lines()), "STOPPED shown"
    )
    stop = "emergency stop, stimulation off. Press P to read again"
    eventually(lambda: _spoken(log)[-1] == stop, "the stop announced")
    spoken = _spoken(log)
    assert spoken[0].startswith("Reading screen.")
    assert "intensity 2 milliamps" in spoken
    tmux.keys("C-q")
    eventually(lambda: not tmux.run("list-sessions").strip(), "the app quit and its window closed")


def _spawn(tmp_path: Path, *args: str, env: dict[str, str] | None = None) -> pexpect.spawn:
    full_env = {**os.environ, "FINGEREYE_HOME": str(tmp_path), "TERM": "xterm-256color"}
    full_env.pop("NO_COLOR", None)
    full_env.update(env or {})
    return pexpect.spawn(
        sys.executable,
        ["-m", "app", *args],
        cwd=str(ROOT),
        env=full_env,
        dimensions=(40, 100),
        timeout=20,
    )


def _run_and_quit(tmp_path: Path, env: dict[str, str] | None = None) -> bytes:
    log = tmp_path / "speech.jsonl"
    child = _spawn(tmp_path, "tui", "--no-speech", "--speech-log", str(log), env=env)
    out = b""
    deadline = time.monotonic() + 30
    # Read all along (a full pty would stall the app) until the page is read and the screen idle.
    while "page ready, 60 words" not in _spoken(log) and time.monotonic() < deadline:
        with contextlib.suppress(pexpect.TIMEOUT):
            out += child.read_nonblocking(65536, timeout=0.1)
    try:
        while True:
            out += child.read_nonblocking(65536, timeout=0.7)
    except pexpect.TIMEOUT:
        pass
    assert "page ready, 60 words" in _spoken(log)
    child.sendcontrol("q")
    child.expect(pexpect.EOF)
    child.close()
    assert child.exitstatus == 0
    return out


def test_escape_codes_show_the_cursor_and_park_it_on_the_focused_control(tmp_path: Path) -> None:
    out = _run_and_quit(tmp_path)
    hide, show = out.rfind(b"\x1b[?25l"), out.rfind(b"\x1b[?25h")
    assert hide >= 0 and show > hide  # Textual hides it on start; we show it after
    moves = re.findall(rb"\x1b\[(\d+);(\d+)H", out)
    row, col = (int(v) for v in moves[-1])
    # The last move of the frame parks the cursor at the Play button's content: the 17th line
    # (title, word, braille, the 8-line diagram, position, status, tracking, then the button's
    # top border), just inside the button's left edge.
    assert (row, col) == (17, 2)


def test_no_color_means_no_colour_codes(tmp_path: Path) -> None:
    coloured = _run_and_quit(tmp_path / "a")
    plain = _run_and_quit(tmp_path / "b", env={"NO_COLOR": "1"})
    colour = re.compile(rb"\x1b\[[0-9;]*(?:38|48);[25];")
    assert colour.search(coloured)  # the check can fail: with colours the codes are there
    assert not colour.search(plain)
    assert b"\x1b[7m" in plain or re.search(rb"\x1b\[[0-9;]*;7[;m]", plain)  # reverse video


def test_tui_without_a_terminal_says_so_in_one_line() -> None:
    run = fingereye("tui", timeout=60)
    assert run.code == 2
    assert run.err.strip() == (
        "fingereye: the full-screen app needs a terminal: use `fingereye tui --plain`"
    )


def test_demo_without_a_terminal_falls_back_to_the_headless_run() -> None:
    run = fingereye("demo", "--no-speech", "--wpm", "400", timeout=120)
    assert run.code == 0, run.err
    assert run.err.strip() == (
        "fingereye: no terminal here, so the demo runs headless (--headless says so)."
    )
    lines = [ln for ln in run.out.splitlines() if ln.strip()]
    assert lines[0] == "⠠⠹  This" and len(lines) >= 55


def test_unknown_profile_is_one_line_and_exit_code_5(tmp_path: Path) -> None:
    child = _spawn(tmp_path, "tui", "--no-speech", "--profile", "nobody")
    child.expect(pexpect.EOF)
    child.close()
    assert child.exitstatus == 5
    text = child.before.decode()
    assert "no profile named 'nobody'" in text and "Traceback" not in text


@needs_tmux
def test_the_cursor_sits_on_the_focused_control_on_every_screen(
    tmux_tui: tuple[Tmux, Path],
) -> None:
    tmux, _log = tmux_tui

    def line_at_cursor() -> str:
        return tmux.lines()[tmux.cursor()[1]]

    assert "Play" in tmux.text_at_cursor(8)  # Reading
    tmux.keys("F3")
    eventually(lambda: "default, in use" in tmux.text_at_cursor(20), "Profiles: the profile")
    tmux.keys("F4")
    eventually(lambda: "Intensity" in tmux.text_at_cursor(14), "Comfort: Intensity")
    tmux.keys("F1")
    eventually(lambda: tmux.text_at_cursor(8) == "F1: Help", "Help: the first line")
    tmux.keys("F5")
    # The PIN field: the cursor in the field's box, at its start, then after what is typed.
    eventually(lambda: "PIN" in tmux.text_at_cursor(3), "PIN screen: in the field")
    x0 = tmux.cursor()[0]
    assert line_at_cursor().lstrip().startswith("┃")  # inside the field's border
    tmux.keys("1", "2")
    eventually(lambda: tmux.cursor()[0] == x0 + 2, "the cursor after the two digits typed")
    assert tmux.cursor()[2]
