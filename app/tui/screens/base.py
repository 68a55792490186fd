"""What every Finger-Eye screen shares: a spoken title, arrow-key focus movement, a header."""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar, cast

from textual.binding import Binding, BindingType
from textual.screen import Screen

if TYPE_CHECKING:
    from app.tui.app import FingerEyeApp


class FingerEyeScreen(Screen[None]):
    """A screen with a name said on arrival (``SCREEN_ID`` is what F2-F5 switch to)."""

    SCREEN_ID = ""
    TITLE_TEXT = ""
    HINT = ""  # said after the title, once, e.g. which keys matter here

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("down", "app.focus_next", "Next control", show=False, id="screen.down"),
        Binding("up", "app.focus_previous", "Previous control", show=False, id="screen.up"),
    ]

    @property
    def fe_app(self) -> FingerEyeApp:
        return cast("FingerEyeApp", self.app)

    def on_mount(self) -> None:
        self.title = self.TITLE_TEXT
        self.sub_title = "Finger-Eye"

    def on_screen_resume(self) -> None:
        arrived = getattr(self.app, "screen_arrived", None)
        if callable(arrived):
            arrived(self)

    def spoken_title(self) -> str:
        return f"{self.TITLE_TEXT} screen" + (f". {self.HINT}" if self.HINT else "")
