"""`fingereye tui --plain` through a pseudo-terminal, as a screen reader user would run it."""

from __future__ import annotations

import json
import os
import re
import sys
from pathlib import Path

import pexpect

from app.sessions.access import ClinicianAccess
from app.sessions.schema import open_database
from app.tui import keymap
from profiles.model import Profile
from profiles.store import ProfileStore, Role
from tests.cli_helpers import fingereye

ROOT = Path(__file__).resolve().parents[2]
PIN = "975310"


def set_pin(home: Path, pin: str) -> None:
    """What `fingereye sessions pin` does: the PIN's peppered scrypt hash in the session log,
    with the device key where the app run with ``FINGEREYE_HOME=home`` looks for it."""
    conn = open_database(home / "data" / "fingereye.sqlite3")
    try:
        ClinicianAccess(conn, key_path=home / "device" / "pin.key").set_pin(pin)
    finally:
        conn.close()


def add_profile(home: Path) -> None:
    """The device's profile as a clinician set it up: 2 mA, comfortable up to the 6 mA ceiling."""
    with ProfileStore.open(home / "data" / "fingereye.sqlite3") as store:
        store.create(
            Profile("default", intensity_ma=2.0, comfort_max_ma=6.0, max_intensity_ma=6.0),
            role=Role.CLINICIAN,
        )


def spawn(
    tmp_path: Path, *args: str, pin: str | None = PIN, profile: bool = True
) -> tuple[pexpect.spawn, Path]:
    log = tmp_path / "speech.jsonl"
    if pin is not None:
        set_pin(tmp_path, pin)
    if profile:
        add_profile(tmp_path)
    env = {**os.environ, "FINGEREYE_HOME": str(tmp_path)}
    child = pexpect.spawn(
        sys.executable,
        ["-m", "app", "tui", "--plain", "--no-speech", "--speech-log", str(log), *args],
        cwd=str(ROOT),
        env=env,
        timeout=20,
        encoding="utf-8",
        dimensions=(24, 100),
    )
    child.expect_exact("Finger-Eye, plain mode.")
    child.expect_exact("page ready, 60 words")
    return child, log


def spoken(log: Path) -> list[str]:
    entries = [json.loads(line) for line in log.read_text(encoding="utf-8").splitlines()]
    return [e["text"] for e in entries if "text" in e]  # not the entries saying speech stopped


def send(child: pexpect.spawn, line: str) -> None:
    child.sendline(line)
    child.expect_exact(line + "\r\n")  # the terminal's echo of what was typed


def test_reading_commands_print_one_line_each_and_never_redraw(tmp_path: Path) -> None:
    child, log = spawn(tmp_path)
    send(child, "p")
    child.expect_exact("reading")
    child.expect_exact("word: This  ⠠⠹")
    child.expect_exact("word: is  ⠊⠎")
    send(child, "pause")
    child.expect_exact("paused")
    send(child, "+")
    child.expect_exact("intensity 2.5 milliamps")
    send(child, "mode audio")
    child.expect_exact("mode audio")
    send(child, "speed 90")
    child.expect_exact("speed 90 words per minute")
    send(child, "3")  # the TUI's digit key: a tenth of the 6 mA ceiling, three times
    child.expect_exact("intensity 2 milliamps")
    send(child, "level 5")
    child.expect_exact("intensity 3 milliamps")
    send(child, "-")
    child.expect_exact("intensity 2.5 milliamps")
    send(child, "status")
    child.expect(r"paused, word '\w+', word \d of 60, line 1, mode audio, intensity 2.5 milliamps")
    send(child, "x")
    child.expect_exact("emergency stop, stimulation off. Press P to read again")
    send(child, "quit")
    child.expect_exact("goodbye")
    child.expect(pexpect.EOF)
    transcript = child.before or ""
    child.close()
    assert child.exitstatus == 0
    assert not re.search(r"\x1b\[(?:\d+;\d+H|2J|\?1049h)", transcript)  # no full-screen codes
    said = spoken(log)
    assert said[0].startswith("Finger-Eye, plain mode.")
    assert "intensity 2.5 milliamps" in said and "mode audio" in said


def test_help_lists_every_command_of_the_key_map(tmp_path: Path) -> None:
    child, _log = spawn(tmp_path)
    send(child, "help")
    child.expect_exact("Commands (word or key, then Enter")
    for key in keymap.GLOBAL_KEYS + keymap.READING_KEYS:
        child.expect(re.escape(key.id) + r"[^\r\n]*: " + re.escape(key.description))
    child.expect_exact("ceiling MA / session MINUTES")
    send(child, "bogus")
    child.expect_exact("unknown command 'bogus': type help for the list")
    send(child, "speed fast")
    child.expect_exact("speed needs a number, for example: speed 90")
    child.sendeof()
    child.expect(pexpect.EOF)


def test_words_step_by_line_and_back(tmp_path: Path) -> None:
    child, _log = spawn(tmp_path)
    send(child, "n")
    child.expect_exact("word: is  ⠊⠎")
    send(child, "b")
    child.expect_exact("word: This  ⠠⠹")
    send(child, "previous")
    child.expect_exact("limit: first word")
    send(child, "l")
    child.expect(r"word: (\S+)")
    first_of_line_2 = child.match.group(1)
    send(child, "s")
    child.expect_exact("spelling: " + ", ".join(first_of_line_2))
    child.sendline("quit")
    child.expect(pexpect.EOF)


def test_clinician_pin_then_ceiling(tmp_path: Path) -> None:
    child, log = spawn(tmp_path)
    send(child, "ceiling 3")
    child.expect_exact("ceilings need clinician access: type clinician")
    send(child, "clinician")
    child.expect_exact("Clinician PIN:")
    child.sendline("1111")
    child.expect_exact("wrong PIN, 2 tries left")
    send(child, "clinician")
    child.expect_exact("Clinician PIN:")
    child.sendline(PIN)
    child.expect_exact("clinician access granted")
    child.expect_exact("Ceilings of default: 6 milliamps, 30 minutes.")
    send(child, "ceiling 3")
    child.expect_exact("saved: maximum intensity 3 milliamps, maximum session 30 minutes")
    send(child, "intensity 9")
    child.expect_exact("intensity 3 milliamps, at the ceiling")  # 9 asked, 3 given
    send(child, "status")
    child.expect_exact("intensity 3 milliamps of at most 3 milliamps")
    send(child, "session 500")
    child.expect_exact("maximum session 500 minutes is outside 1-240")
    send(child, "lock")
    child.expect_exact("clinician access locked")
    child.sendline("quit")
    child.expect(pexpect.EOF)
    assert PIN not in "".join(spoken(log))  # the PIN is never spoken
    assert child.before is not None and PIN not in child.before  # nor echoed on a terminal


def test_without_a_pin_it_says_how_a_clinician_sets_one(tmp_path: Path) -> None:
    child, log = spawn(tmp_path, pin=None)
    send(child, "clinician")
    child.expect_exact("A clinician sets one on the command line with: fingereye sessions pin")
    child.sendline("quit")
    child.expect(pexpect.EOF)
    assert any("fingereye sessions pin" in s for s in spoken(log))


def test_a_plain_reading_session_lands_in_the_log(tmp_path: Path) -> None:
    child, _log = spawn(tmp_path, "--user", "ana")
    send(child, "p")
    child.expect_exact("word: This  ⠠⠹")
    child.expect_exact("word: is  ⠊⠎")
    send(child, "x")
    child.expect_exact("emergency stop, stimulation off")
    send(child, "quit")
    child.expect(pexpect.EOF)
    child.close()
    conn = open_database(tmp_path / "data" / "fingereye.sqlite3")
    try:
        sessions = [tuple(r) for r in conn.execute("SELECT user, end_reason FROM sessions")]
        words = [r[0] for r in conn.execute("SELECT word FROM words ORDER BY t_unix_s")]
        kinds = [r[0] for r in conn.execute("SELECT kind FROM session_events")]
    finally:
        conn.close()
    assert sessions == [("ana", "ended")]
    assert words[:2] == ["This", "is"]
    assert "emergency_stop" in kinds


def test_profiles_and_no_self_voicing(tmp_path: Path) -> None:
    child, log = spawn(tmp_path, "--no-self-voicing")
    send(child, "profiles")
    child.expect_exact("Profiles: 1 profile. Type profile and a name or number")
    child.expect_exact("1. default, in use: braille, 60 words per minute, grade 2 UEB")
    send(child, "profile 1")
    child.expect_exact("profile default: mode braille, speed 60 words per minute")
    send(child, "profile nobody")
    child.expect_exact("no profile named 'nobody' (profiles: default)")
    child.sendline("quit")
    child.expect(pexpect.EOF)
    assert not log.exists() or spoken(log) == []


def test_plain_mode_reads_lines_from_a_pipe_too() -> None:
    # No terminal at all (a braille display's own pipe, a script): the same commands work.
    run = fingereye("tui", "--plain", "--no-speech", "--profile", "default", timeout=60)
    assert run.code == 0, run.err
    assert run.out.splitlines()[0].startswith("Finger-Eye, plain mode.")


def test_plain_mode_unknown_profile_is_exit_5() -> None:
    run = fingereye("tui", "--plain", "--profile", "nobody", timeout=60)
    assert run.code == 5
    assert run.err.strip() == "fingereye: no profile named 'nobody' (profiles: default)"
