"""The Help screen: every key, one focusable line each (F1 also speaks them all)."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.widgets import Header

from app.tui import keymap
from app.tui.screens.base import FingerEyeScreen
from app.tui.widgets.controls import Column, HelpLine, KeyHint


class HelpScreen(FingerEyeScreen):
    SCREEN_ID = "help"
    TITLE_TEXT = "Help"
    HINT = "Down and Up move through the keys, Escape goes back"

    def spoken_title(self) -> str:
        # F1 lists and speaks every key: the whole list is said on arrival, then the focused line.
        return f"{super().spoken_title()}. {keymap.spoken_help()}"

    def compose(self) -> ComposeResult:
        yield Header(show_clock=False, icon="")
        with Column(id="help-body"):
            for line in keymap.help_lines():
                yield HelpLine(line)
        yield KeyHint()
