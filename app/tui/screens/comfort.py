"""The Comfort screen: adjust the intensity and mark the perception threshold and comfort maximum.

The guided calibration (ascending and descending staircases) belongs to the clinician issue and
plugs in here; this screen is the part every user needs: feel, adjust, mark, save.
"""

from __future__ import annotations

from textual.app import ComposeResult
from textual.widgets import Button, Header, Static

from app.tui.backend import ReadingState
from app.tui.screens.base import FingerEyeScreen
from app.tui.widgets.controls import ActionButton, Column, KeyHint, Setting


def _ma(value: float | None) -> str:
    return "not measured" if value is None else f"{value:g} mA"


class ComfortScreen(FingerEyeScreen):
    SCREEN_ID = "comfort"
    TITLE_TEXT = "Comfort"
    HINT = "Left and Right on Intensity change it; the clinician ceiling always holds"

    def compose(self) -> ComposeResult:
        yield Header(show_clock=False, icon="")
        with Column(id="comfort-body"):
            yield Static("", id="comfort-profile")
            yield Setting("Intensity", "", id="intensity")
            yield Static("", id="comfort-values")
            yield ActionButton("Mark as perception threshold", id="mark-threshold")
            yield ActionButton("Mark as comfort maximum", id="mark-comfort")
            yield ActionButton("Save to profile", id="save-comfort")
            yield ActionButton("Emergency stop", id="emergency", hint="keys Control X or F12")
        yield KeyHint()

    def on_mount(self) -> None:
        super().on_mount()
        self.show_state(self.fe_app.backend.state())

    def show_state(self, st: ReadingState) -> None:
        app = self.fe_app
        profile = app.current_profile()
        self.query_one("#comfort-profile", Static).update(
            f"Profile: {profile.name}. Clinician ceiling {profile.max_intensity_ma:g} mA."
        )
        self.query_one(
            "#intensity", Setting
        ).value = f"{st.intensity_ma:g} mA of at most {st.limit_ma:g} mA"
        self.query_one("#comfort-values", Static).update(
            f"Perception threshold: {_ma(app.draft_threshold_ma)}. "
            f"Comfort maximum: {_ma(app.draft_comfort_max_ma)}."
        )

    def on_button_pressed(self, event: Button.Pressed) -> None:
        app = self.fe_app
        st = app.backend.state()
        if event.button.id == "mark-threshold":
            event.stop()
            app.draft_threshold_ma = st.intensity_ma
            app.announce(f"perception threshold {st.intensity_ma:g} milliamps, not yet saved")
        elif event.button.id == "mark-comfort":
            event.stop()
            app.draft_comfort_max_ma = st.intensity_ma
            app.announce(f"comfort maximum {st.intensity_ma:g} milliamps, not yet saved")
        elif event.button.id == "save-comfort":
            event.stop()
            app.save_comfort()
        self.show_state(app.backend.state())
