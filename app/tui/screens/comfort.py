"""The Comfort screen: adjust the intensity and mark the perception threshold and comfort maximum.

Feel, adjust, mark, save: the part every user needs. The guided calibration (the clinician
issue's staircase or bisection on the glove, stored as a clinician change) starts here too, with
its button or G, behind the clinician PIN (app/tui/screens/calibration.py).
"""

from __future__ import annotations

from typing import ClassVar

from textual.app import ComposeResult
from textual.binding import BindingType
from textual.widgets import Button, Header, Static

from app.reading.backend import ReadingState
from app.tui import keymap
from app.tui.screens.base import FingerEyeScreen
from app.tui.screens.calibration import CalibrationPinScreen
from app.tui.widgets.controls import ActionButton, Column, KeyHint, Setting


def _ma(value: float | None) -> str:
    return "not measured" if value is None else f"{value:g} mA"


class ComfortScreen(FingerEyeScreen):
    SCREEN_ID = "comfort"
    TITLE_TEXT = "Comfort"
    HINT = (
        "Left and Right on Intensity change it; the clinician ceiling always holds; "
        "G: guided calibration, with the clinician PIN"
    )

    BINDINGS: ClassVar[list[BindingType]] = [
        *FingerEyeScreen.BINDINGS,
        *keymap.bindings(keymap.COMFORT_KEYS),
    ]

    def compose(self) -> ComposeResult:
        yield Header(show_clock=False, icon="")
        with Column(id="comfort-body"):
            yield Static("", id="comfort-profile")
            yield Setting("Intensity", "", id="intensity")
            yield Static("", id="comfort-values")
            yield ActionButton("Mark as perception threshold", id="mark-threshold")
            yield ActionButton("Mark as comfort maximum", id="mark-comfort")
            yield ActionButton("Save to profile", id="save-comfort")
            yield ActionButton(
                "Guided calibration", id="guided-calibration", hint="key G, clinician PIN"
            )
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
        elif event.button.id == "guided-calibration":
            event.stop()
            self.action_guided_calibration()
        self.show_state(app.backend.state())

    def action_guided_calibration(self) -> None:
        self.app.push_screen(CalibrationPinScreen())  # Escape comes back here
