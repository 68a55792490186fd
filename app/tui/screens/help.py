"""The Help screen: every key, one focusable line each, said as focus reaches it.

Down and Up move line by line; typing letters jumps to the next line with a word that starts
with them (type-ahead, as in a screen reader's list: F1 then Q is the line about quitting).
"""

from __future__ import annotations

import time

from textual import events
from textual.app import ComposeResult
from textual.widgets import Header

from app.i18n import N_, _
from app.tui import keymap
from app.tui.screens.base import FingerEyeScreen
from app.tui.widgets.controls import Column, HelpLine, KeyHint

TYPE_AHEAD_RESET_S = 1.0  # a pause this long starts a new search


def matches(text: str, typed: str) -> bool:
    """True when a word of ``text`` starts with ``typed`` (case and punctuation ignored)."""
    typed = typed.lower()
    words = [w.strip(".,:;()'\"").lower() for w in text.split()]
    return any(w.startswith(typed) for w in words if w)


class HelpScreen(FingerEyeScreen):
    SCREEN_ID = "help"
    TITLE_TEXT = N_("Help")

    def __init__(self) -> None:
        super().__init__()
        self._typed = ""
        self._typed_at = 0.0

    def spoken_title(self) -> str:
        n = len(keymap.help_lines())
        return _(
            "Help screen. {count} lines, one per key. Down and Up read them one by one; type a "
            "letter to jump to a key, Q for quit; Escape goes back"
        ).format(count=n)

    def compose(self) -> ComposeResult:
        yield Header(show_clock=False, icon="")
        with Column(id="help-body"):
            for line in keymap.help_lines():
                yield HelpLine(line)
        yield KeyHint()

    def on_key(self, event: events.Key) -> None:
        char = event.character
        if not char or not char.isalpha() or len(char) != 1:
            return  # Down, Up, Escape, digits and the function keys keep their meaning
        event.stop()
        event.prevent_default()
        # The key's own time (when the terminal sent it), so a burst typed quickly stays one
        # search even when a loaded machine handles its keys late.
        now = float(getattr(event, "time", 0.0) or time.monotonic())
        if now - self._typed_at > TYPE_AHEAD_RESET_S:
            self._typed = ""
        self._typed_at = now
        self._typed += char
        self.jump_to(self._typed)

    def jump_to(self, typed: str) -> None:
        lines = list(self.query(HelpLine))
        current = self.focused
        start = lines.index(current) if isinstance(current, HelpLine) else -1
        # A new search starts after the focused line; a longer one may stay on it.
        first = start + 1 if len(typed) == 1 else max(start, 0)
        order = lines[first:] + lines[:first]
        for line in order:
            if matches(line.text, typed):
                if line is current:
                    if len(typed) == 1:  # the only line with that letter: said again
                        self.fe_app.announce(line.spoken())
                else:
                    # At once, not later: the next key of a quick burst searches from here.
                    self.set_focus(line)
                return
        self.fe_app.announce(
            _("no key line with a word starting {letters}").format(letters=typed.upper())
        )
