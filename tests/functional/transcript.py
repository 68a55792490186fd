"""Helpers for the speech-transcript tests: what the app said, read from its ``--speech-log``.

The tests press keys chosen only from what the log says (the first prompt, the Help list), the
way a blind user decides them by ear.
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable
from pathlib import Path

from app.reading.speech_log import heard, read_log

#: How a key is said -> how tmux sends it (the first of "Control X or F12").
_SAID_TO_TMUX = {
    "plus": "+",
    "minus": "-",
    "period": ".",
    "comma": ",",
    "escape": "Escape",
    "space": "Space",
    "enter": "Enter",
    "tab": "Tab",
}


def tmux_key(said: str) -> str:
    """ "Control X or F12" -> "C-x"; "Plus" -> "+"; "P" -> "p"; "F3" -> "F3"."""
    first = said.split(" or ")[0].strip()
    if first.startswith("Control "):
        return "C-" + first.removeprefix("Control ").lower()
    if re.fullmatch(r"F\d+", first):
        return first
    if len(first) == 1:
        return first.lower()
    return _SAID_TO_TMUX.get(first.lower(), first)


class Transcript:
    """The speech log of one run, polled."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.mark = 0

    def entries(self) -> list[dict[str, object]]:
        return read_log(self.path)

    def texts(self) -> list[str]:
        return [str(e["text"]) for e in self.entries() if "text" in e]

    def new(self) -> list[str]:
        """What was said since the last :meth:`set_mark`."""
        return self.texts()[self.mark :]

    def set_mark(self) -> None:
        self.mark = len(self.texts())

    def wait_for(self, check: Callable[[str], bool], what: str, timeout_s: float = 20.0) -> str:
        """The first utterance since the mark that passes ``check``; the mark moves past it."""
        deadline = time.monotonic() + timeout_s
        while True:
            texts = self.texts()
            for i in range(self.mark, len(texts)):
                if check(texts[i]):
                    self.mark = i + 1
                    return texts[i]
            if time.monotonic() > deadline:
                raise AssertionError(f"never said: {what}; said since: {texts[self.mark :]}")
            time.sleep(0.05)

    def wait_said(self, phrase: str, timeout_s: float = 20.0) -> str:
        return self.wait_for(lambda t: phrase in t, repr(phrase), timeout_s)

    def heard(self, text: str) -> bool:
        return heard(self.entries(), text)


def help_line_key(line: str) -> str:
    """The key of a Help line: "Control Q: Quit Finger-Eye" -> "Control Q"."""
    return line.split(": ", 1)[0].split(". ")[-1]
