"""What every Finger-Eye screen shares: a spoken title, arrow-key focus movement, a header."""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar, cast

from textual.binding import Binding, BindingType
from textual.screen import Screen

from app.i18n import N_, _

if TYPE_CHECKING:
    from app.tui.app import FingerEyeApp


class FingerEyeScreen(Screen[None]):
    """A screen with a name said on arrival (``SCREEN_ID`` is what F2-F5 switch to)."""

    SCREEN_ID = ""
    TITLE_TEXT = ""  # marked with N_(), said and shown in the reader's language
    HINT = ""  # said after the title, once, e.g. which keys matter here (N_() too)

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("down", "app.focus_next", N_("Next control"), show=False, id="screen.down"),
        Binding("up", "app.focus_previous", N_("Previous control"), show=False, id="screen.up"),
    ]

    @property
    def fe_app(self) -> FingerEyeApp:
        return cast("FingerEyeApp", self.app)

    @property
    def title_text(self) -> str:
        """The screen's title in the reader's language."""
        return _(self.TITLE_TEXT) if self.TITLE_TEXT else ""

    def on_mount(self) -> None:
        self.title = self.title_text
        self.sub_title = "Finger-Eye"

    def on_screen_resume(self) -> None:
        arrived = getattr(self.app, "screen_arrived", None)
        if callable(arrived):
            arrived(self)

    def spoken_title(self) -> str:
        title = _("{title} screen").format(title=self.title_text)
        return title + (f". {_(self.HINT)}" if self.HINT else "")
