"""The speech-transcript test: the real TUI in a real terminal (tmux), used by ear alone.

Every key pressed is chosen from what the app said (its ``--speech-log``): the first prompt names
the reading key and the help key; the Help list, searched by type-ahead, names every other key.
The assertions are on the spoken words, for the ten core tasks: start reading, pause/resume,
emergency stop, mode braille->audio->both, intensity up/down, reading speed, braille grade,
create and switch profile, help and quit, the comfort prompt.
"""

from __future__ import annotations

import re
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from app.voice.control import NO_MICROPHONE
from drivers.speech.base import EspeakSpeech
from tests.functional.test_tui_terminal import ROOT, Tmux, eventually, needs_tmux
from tests.functional.transcript import Transcript, help_line_key, tmux_key

#: Real speech (espeak-ng, to the null sink where there is no sound card) when there is one, so
#: every utterance has its real length and a notice cut off is seen in the log.
SPEECH = [] if EspeakSpeech.check() else ["--no-speech"]


class EarUser:
    """Presses keys in tmux and listens to the speech log."""

    def __init__(self, tmux: Tmux, said: Transcript) -> None:
        self.tmux = tmux
        self.said = said
        self.presses = 0

    def press(self, *keys: str) -> None:
        self.said.set_mark()
        self.presses += len(keys)
        self.tmux.keys(*keys)

    def type(self, text: str) -> None:
        """Letters sent together, as a quick typist types them (type-ahead, a name)."""
        self.said.set_mark()
        self.presses += len(text)
        self.tmux.run("send-keys", "-t", "t", "-l", text)

    def ensure_armed(self, play: str) -> None:
        """F6 says the state; after a stop (a glove fault on a loaded machine trips the
        simulated board's 100 ms watchdog now and then) P re-arms, as a user would do."""
        self.press("F6")
        where = self.said.wait_said("Reading screen. ")
        if "stopped" in where:
            self.press(play)
            self.said.wait_said("reading")
        if "paused" not in where:
            self.press(play)
            self.said.wait_said("paused")

    def learn(self, word: str, help_key: str, back_key: str) -> str:
        """Open Help, type ``word``, and take the key from the line said; then go back."""
        self.press(help_key)
        self.said.wait_said("Help screen")
        self.type(word)
        line = self.said.wait_for(
            lambda t: bool(re.search(rf"\b{re.escape(word)}", t, re.IGNORECASE)) and ": " in t,
            f"a help line with {word!r}",
        )
        self.press(back_key)
        self.said.wait_said("Reading screen")
        return tmux_key(help_line_key(line))


def start(tmp_path: Path, *args: str) -> tuple[Tmux, Transcript]:
    log = tmp_path / "speech.jsonl"
    tmux = Tmux(str(tmp_path / "tmux.sock"))
    command = (
        f"sleep 0.5; cd {ROOT} && FINGEREYE_HOME={tmp_path} OMP_THREAD_LIMIT=1 "
        f"{sys.executable} -m app tui {' '.join(SPEECH)} --speech-log {log} {' '.join(args)}"
    )
    tmux.run("new-session", "-d", "-s", "t", "-x", "100", "-y", "40", command)
    return tmux, Transcript(log)


@pytest.fixture
def tui(tmp_path: Path) -> Iterator[EarUser]:
    tmux, said = start(tmp_path, "--comfort-minutes", "0")
    try:
        yield EarUser(tmux, said)
    finally:
        tmux.run("kill-server")


@needs_tmux
def test_the_ten_core_tasks_by_ear_in_the_tui(tui: EarUser) -> None:
    said = tui.said
    done: list[str] = []
    first = said.wait_for(lambda t: t.startswith("Reading screen."), "the first prompt", 40)
    # "Reading screen. P starts and pauses, F1 lists every key. Play, button, key P"
    m = re.search(r"(\w+) starts and pauses, (\w+) lists every key", first)
    assert m, first
    play, help_key = tmux_key(m.group(1)), tmux_key(m.group(2))
    said.wait_said("page ready, 60 words", 40)

    # 1. Start reading (pressed as the page-ready notice begins: the notice is still heard).
    tui.press(play)
    said.wait_said("reading")
    done.append("start reading")

    # 2. Pause and resume.
    tui.press(play)
    said.wait_said("paused")
    tui.press(play)
    said.wait_said("reading")
    done.append("pause/resume")

    # Help names every other key; Escape (said in the Help title) goes back.
    tui.press(help_key)
    title = said.wait_said("Help screen")
    back = tmux_key(re.search(r"(\w+) goes back", title).group(1))  # type: ignore[union-attr]
    tui.press(back)
    said.wait_said("Reading screen")

    # 3. Emergency stop.
    stop = tui.learn("emergency", help_key, back)
    tui.press(stop)
    said.wait_said("emergency stop, stimulation off")
    tui.press("F6")  # where am I: the state is said
    assert "stopped" in said.wait_said("Reading screen. ")
    tui.press(play)
    said.wait_said("reading")
    tui.press(play)
    said.wait_said("paused")
    done.append("emergency stop")

    # 4. Mode braille -> audio -> both.
    mode = tui.learn("output", help_key, back)
    for expected in ("mode audio", "mode both", "mode braille"):
        tui.press(mode)
        said.wait_said(expected)
    done.append("mode")

    # 5. Intensity up and down.
    stronger = tui.learn("stronger", help_key, back)
    weaker = tui.learn("weaker", help_key, back)
    tui.ensure_armed(play)
    tui.press(stronger)
    up = float(said.wait_for(lambda t: t.startswith("intensity "), "intensity").split()[1])
    tui.press(weaker)
    down = float(said.wait_for(lambda t: t.startswith("intensity "), "intensity").split()[1])
    assert down < up
    done.append("intensity")

    # 6. Reading speed.
    faster = tui.learn("faster", help_key, back)
    tui.press(faster)
    said.wait_said("speed 70 words per minute")
    done.append("reading speed")

    # 7. Braille grade.
    grade = tui.learn("grade", help_key, back)
    tui.press(grade)
    said.wait_said("braille grade 1 UEB")
    tui.press(grade)
    said.wait_said("braille grade 2 UEB")
    done.append("braille grade")

    # 8. Create a profile and switch to it.
    profiles = tui.learn("profiles", help_key, back)
    activate = tui.learn("activate", help_key, back)
    next_control = tui.learn("tab", help_key, back)
    tui.press(profiles)
    assert "name field" in said.wait_said("Profiles screen")
    for _ in range(12):
        tui.press(next_control)
        if said.wait_for(lambda t: True, "focus", 10).startswith("New profile name"):
            break
    else:
        raise AssertionError("never reached the name field")
    tui.type("Bob")
    for _ in range(6):
        tui.press(next_control)
        if said.wait_for(lambda t: True, "focus", 10).startswith("Create, button"):
            break
    tui.press(activate)
    said.wait_said("created profile Bob")
    for _ in range(12):
        tui.press(next_control)
        if said.wait_for(lambda t: True, "focus", 10).startswith("Bob, button"):
            break
    else:
        raise AssertionError("never reached Bob's button")
    tui.press(activate)
    said.wait_said("profile Bob: mode braille")
    tui.press(back)
    said.wait_said("Reading screen")
    done.append("create and switch profile")

    # 9. Help and quit: the line about quitting in at most 5 presses from F1.
    before = tui.presses
    tui.press(help_key)
    said.wait_said("Help screen")
    tui.type("q")
    quit_line = said.wait_for(lambda t: "Quit" in t, "the quit line")
    assert tui.presses - before <= 5
    tui.press(tmux_key(help_line_key(quit_line)))
    said.wait_said("goodbye")
    eventually(lambda: not tui.tmux.run("list-sessions").strip(), "the app quit", 15)
    done.append("help and quit")

    # Nothing nobody asked for was lost to the early keys.
    assert said.heard("page ready, 60 words"), said.entries()[:12]
    if NO_MICROPHONE in said.texts():
        assert said.heard(NO_MICROPHONE)
    assert len(done) == 9  # the tenth, the comfort prompt, is the test below


@needs_tmux
def test_the_comfort_prompt_by_ear_in_the_tui(tmp_path: Path) -> None:
    tmux, said = start(tmp_path, "--comfort-minutes", "0.1")
    try:
        user = EarUser(tmux, said)
        first = said.wait_for(lambda t: t.startswith("Reading screen."), "the first prompt", 40)
        play = tmux_key(re.search(r"(\w+) starts and pauses", first).group(1))  # type: ignore[union-attr]
        said.wait_said("page ready, 60 words", 40)
        user.press(play)
        said.wait_said("reading")
        question = said.wait_said("How comfortable is the stimulation?", 40)
        m = re.search(r"Press(?: or say)? (\d) to (\d)", question)
        assert m, question
        if NO_MICROPHONE in said.texts():
            assert "say" not in question  # nothing hears a spoken answer
        user.press("4")
        said.wait_said("Comfort 4 noted.")
        time.sleep(0.2)
    finally:
        tmux.run("kill-server")
