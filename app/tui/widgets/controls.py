"""Focusable controls that say what they are: buttons (Space and Enter) and settings.

Every control has ``spoken()``: its name, its value and its kind, as self-voicing announces it
when it gains focus.
"""

from __future__ import annotations

from typing import ClassVar

from textual.binding import Binding, BindingType
from textual.containers import VerticalScroll
from textual.reactive import reactive
from textual.widget import Widget
from textual.widgets import Button, Input, Static

from app.i18n import _
from app.reading.phrases import speakable
from app.tui import keymap
from app.tui.messages import SettingChanged


class ActionButton(Button):
    """A button that Space activates as well as Enter (Textual's reacts to Enter only)."""

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("enter", "press", "Activate", show=False, id="button.enter"),
        Binding("space", "press", "Activate", show=False, id="button.space"),
    ]

    def __init__(self, label: str, *, hint: str = "", **kwargs: object) -> None:
        super().__init__(label, **kwargs)  # type: ignore[arg-type]
        self.hint = hint

    def spoken(self) -> str:
        hint = f", {self.hint}" if self.hint else ""  # e.g. "key P" or "2 of 3"
        return _("{label}, button{hint}").format(label=self.label, hint=hint)


class Setting(Widget, can_focus=True):
    """A named value; Left and Right change it, Space and Enter step it or say it."""

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("left", "step(-1)", "Less", show=False, id="setting.left"),
        Binding("right", "step(1)", "More", show=False, id="setting.right"),
        Binding("space", "activate", "Activate", show=False, id="setting.space"),
        Binding("enter", "activate", "Activate", show=False, id="setting.enter"),
    ]

    value: reactive[str] = reactive("")

    def __init__(
        self, label: str, value: str = "", *, cycles: bool = False, id: str | None = None
    ) -> None:
        super().__init__(id=id)
        self.label = label
        self.cycles = cycles  # Space/Enter moves to the next value (a choice), else says it
        self.set_reactive(Setting.value, value)

    def render(self) -> str:
        marker = "▶ " if self.has_focus else "  "  # focus shown by shape, not colour alone
        return f"{marker}{self.label}: {self.value}  (Left/Right)"

    def on_focus(self) -> None:
        self.refresh()

    def on_blur(self) -> None:
        self.refresh()

    def spoken(self) -> str:
        how = (
            _("Space or Left and Right change it") if self.cycles else _("Left and Right change it")
        )
        return _("{label}, {value}, setting, {how}").format(
            label=self.label, value=speakable(self.value), how=how
        )

    def action_step(self, step: int) -> None:
        self.post_message(SettingChanged(self.id or self.label, step))

    def action_activate(self) -> None:
        self.post_message(SettingChanged(self.id or self.label, 1 if self.cycles else 0))


class BrailleSetting(Setting):
    """Braille grade and code: Left and Right switch the grade, Space or Enter the code."""

    def spoken(self) -> str:
        return _(
            "{label}, {value}, setting, Left and Right switch the grade, Space the code"
        ).format(label=self.label, value=self.value)


class HelpLine(Static, can_focus=True):
    """One line of help that can be focused, so a braille display and the cursor can follow."""

    def __init__(self, text: str) -> None:
        super().__init__(text)
        self.text = text

    def spoken(self) -> str:
        return self.text


def spoken_for(widget: Widget) -> str:
    """What self-voicing says when ``widget`` gains focus."""
    speak = getattr(widget, "spoken", None)
    if callable(speak):
        return str(speak())
    if isinstance(widget, Input):
        kind = _("password edit") if widget.password else _("edit")
        label = widget.placeholder or widget.id or _("text")
        typed = (
            _(", {count} characters typed").format(count=len(widget.value))
            if widget.value
            else _(", empty")
        )
        return f"{label}, {kind}{typed}"
    return widget.id or type(widget).__name__


class Column(VerticalScroll, can_focus=False, inherit_bindings=False):
    """A scrolling column that never takes focus itself: focus goes to the controls in it.

    Its scroll bindings are dropped: Down and Up move focus from control to control (the
    screen's bindings), and focusing a control scrolls it into view, so a long column (Help)
    never swallows Down as a silent scroll."""


class KeyHint(Static):
    """The always-useful keys, written out in full on the last line (Textual's footer truncates
    long descriptions, and its key symbols are hard to read magnified)."""

    KEY_IDS = ("help", "stop", "back", "quit")

    def __init__(self) -> None:
        keys = {k.id: k for k in keymap.GLOBAL_KEYS}
        text = "   ".join(f"{keys[i].spoken.split(' or ')[0]} {i}" for i in self.KEY_IDS)
        super().__init__(text, id="key-hint")
