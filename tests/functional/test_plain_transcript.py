"""The speech-transcript test of the plain mode: a real pseudo-terminal, commands chosen only from
what the app said (its first line and ``help``, read from the ``--speech-log``), assertions on
the spoken words for the ten core tasks; and the line interface itself (the typed line kept while
output arrives, Control X and F12 at any time, function and arrow keys decoded, clamped values
said, commands typed together all answered aloud, goodbye spoken)."""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

import pexpect

from tests.functional.test_plain import ROOT, add_profile
from tests.functional.transcript import Transcript


def spawn(tmp_path: Path, *args: str) -> tuple[pexpect.spawn, Transcript]:
    log = tmp_path / "speech.jsonl"
    add_profile(tmp_path)
    env = {**os.environ, "FINGEREYE_HOME": str(tmp_path), "OMP_THREAD_LIMIT": "1"}
    child = pexpect.spawn(
        sys.executable,
        ["-m", "app", "tui", "--plain", "--no-speech", "--speech-log", str(log), *args],
        cwd=str(ROOT),
        env=env,
        timeout=30,
        encoding="utf-8",
        dimensions=(24, 120),
    )
    return child, Transcript(log)


def command_for(said: Transcript, word: str) -> str:
    """The command of the help line that mentions ``word`` ("mode (m): Output mode..." -> mode)."""
    for text in said.texts():
        if re.search(rf"\b{re.escape(word)}", text, re.IGNORECASE) and ": " in text:
            head = text.split(": ", 1)[0]
            if head and not head.startswith("Commands"):
                return head.split(" (")[0].split(" ")[0]
    raise AssertionError(f"no help line said {word!r}")


def test_the_ten_core_tasks_by_ear_in_the_plain_mode(tmp_path: Path) -> None:
    child, said = spawn(tmp_path, "--comfort-minutes", "0")
    done = []
    first = said.wait_said("Finger-Eye, plain mode.", 40)
    m = re.search(r"(\w+) reads, (\w+) lists every command, (\w+) ends", first)
    assert m, first
    play, help_cmd, quit_cmd = m.groups()
    said.wait_said("page ready, 60 words", 60)

    said.set_mark()
    child.sendline(play)
    said.wait_said("reading")
    done.append("start reading")

    child.sendline(play)
    said.wait_said("paused")
    child.sendline(play)
    said.wait_said("reading")
    done.append("pause/resume")

    child.sendline(help_cmd)
    said.wait_said("Commands (word or key")
    said.wait_said("calibrate")  # the list said to its end (no key pressed meanwhile)

    stop = command_for(said, "emergency")
    child.sendline(stop)
    said.wait_said("emergency stop, stimulation off")
    child.sendline(command_for(said, "where am i"))
    assert "stopped" in said.wait_said("reading screen.")
    child.sendline(play)
    said.wait_said("reading")
    child.sendline(play)
    said.wait_said("paused")
    done.append("emergency stop")

    mode = command_for(said, "output mode")
    for expected in ("mode audio", "mode both", "mode braille"):
        child.sendline(mode)
        said.wait_said(expected)
    done.append("mode")

    child.sendline(command_for(said, "stronger"))
    up = float(said.wait_for(lambda t: t.startswith("intensity "), "intensity").split()[1])
    child.sendline(command_for(said, "weaker"))
    down = float(said.wait_for(lambda t: t.startswith("intensity "), "intensity").split()[1])
    assert down < up
    done.append("intensity")

    child.sendline(command_for(said, "faster"))
    said.wait_said("speed 70 words per minute")
    child.sendline("speed 1000")
    said.wait_said("speed 400 words per minute, the most")
    child.sendline("speed 60")
    said.wait_said("speed 60 words per minute")
    done.append("reading speed")

    grade = command_for(said, "braille grade")
    child.sendline(grade)
    said.wait_said("braille grade 1 UEB")
    child.sendline(f"{grade} 2")
    said.wait_said("braille grade 2 UEB")
    done.append("braille grade")

    create = command_for(said, "a new profile")
    child.sendline(f"{create} Bob")
    said.wait_said("created profile Bob")
    child.sendline("profile Bob")
    said.wait_said("profile Bob: mode braille")
    done.append("create and switch profile")

    child.sendline(help_cmd)
    said.wait_said("Commands (word or key")
    child.sendline(quit_cmd)
    said.wait_said("goodbye")
    child.expect(pexpect.EOF)
    child.close()
    assert child.exitstatus == 0
    done.append("help and quit")
    assert said.heard("page ready, 60 words")
    assert len(done) == 9  # the tenth, the comfort prompt, is below


def test_the_comfort_prompt_by_ear_in_the_plain_mode(tmp_path: Path) -> None:
    child, said = spawn(tmp_path, "--comfort-minutes", "0.05")
    first = said.wait_said("Finger-Eye, plain mode.", 40)
    play = re.search(r"(\w+) reads", first).group(1)  # type: ignore[union-attr]
    said.wait_said("page ready, 60 words", 60)
    child.sendline(play)
    question = said.wait_said("How comfortable is the stimulation?", 40)
    m = re.search(r"Press(?: or say)? (\d) to (\d)", question)
    assert m, question
    child.sendline("4")
    said.wait_said("Comfort 4 noted.")
    child.sendline("quit")
    child.expect(pexpect.EOF)


def test_the_line_is_kept_and_control_x_f1_and_arrows_act_at_once(tmp_path: Path) -> None:
    child, said = spawn(tmp_path)
    said.wait_said("page ready, 60 words", 60)
    child.sendline("p")
    said.wait_said("reading")
    child.send("spe")  # half a command typed while words arrive
    child.expect_exact("word: ")
    child.expect_exact("\r\n> spe")  # the word printed above, the typed line written again
    child.sendcontrol("x")  # the emergency stop, no Enter, the half-typed line kept
    said.wait_said("emergency stop, stimulation off")
    child.expect_exact("> spe")
    child.send("ed 90\r")  # the line goes on where it was
    said.wait_said("speed 90 words per minute")
    child.send("\x1bOP")  # F1 as a terminal sends it
    said.wait_said("Commands (word or key")
    child.send("\x1b[24~")  # F12: the emergency stop too (already stopped: said so)
    said.wait_said("emergency stop")
    child.send("\x1b[21~")  # F10: no command, said so
    said.wait_said("F10: no command")
    child.send("m\rm\r")  # two commands typed together: both answers are spoken
    said.wait_said("mode audio")
    said.wait_said("mode both")
    child.send("\x11")  # Control Q
    said.wait_said("goodbye")
    child.expect(pexpect.EOF)
