"""The Profiles screen: one button per profile on this device; activating one applies it."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.widgets import Button, Header, Static

from app.tui.screens.base import FingerEyeScreen
from app.tui.widgets.controls import ActionButton, Column, KeyHint


class ProfilesScreen(FingerEyeScreen):
    SCREEN_ID = "profiles"
    TITLE_TEXT = "Profiles"

    def compose(self) -> ComposeResult:
        yield Header(show_clock=False, icon="")
        app = self.fe_app
        names = app.profiles.names()
        with Column(id="profiles-body"):
            yield Static(f"{len(names)} profiles on this device. Activate one to use it.")
            for i, name in enumerate(names):
                profile = app.profiles.get(name)
                current = ", in use" if name == app.profile_name else ""
                yield ActionButton(
                    f"{name}{current}",
                    id=f"profile-{i}",
                    hint=f"{profile.summary()}, {i + 1} of {len(names)}",
                    name=name,
                )
        yield KeyHint()

    def on_button_pressed(self, event: Button.Pressed) -> None:
        if event.button.name:
            event.stop()
            self.fe_app.use_profile(event.button.name)
            for button in self.query(ActionButton):
                in_use = button.name == self.fe_app.profile_name
                button.label = f"{button.name}{', in use' if in_use else ''}"
