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

from app.i18n import N_, _
from app.reading.backend import ReadingState
from app.tui import keymap
from app.tui.screens.base import FingerEyeScreen
from app.tui.screens.calibration import CalibrationPinScreen
from app.tui.widgets.controls import ActionButton, Column, KeyHint, Setting


def _ma(value: float | None) -> str:
    return _("not measured") if value is None else f"{value:g} mA"


class ComfortScreen(FingerEyeScreen):
    SCREEN_ID = "comfort"
    TITLE_TEXT = N_("Comfort")
    HINT = N_(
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
            yield Setting(_("Intensity"), "", id="intensity")
            yield Static("", id="comfort-values")
            yield ActionButton(_("Mark as perception threshold"), id="mark-threshold")
            yield ActionButton(_("Mark as comfort maximum"), id="mark-comfort")
            yield ActionButton(_("Save to profile"), id="save-comfort")
            yield ActionButton(
                _("Guided calibration"), id="guided-calibration", hint=_("key G, clinician PIN")
            )
            yield ActionButton(_("Emergency stop"), id="emergency", hint=_("keys Control X or F12"))
        yield KeyHint()

    def on_mount(self) -> None:
        super().on_mount()
        self.show_state(self.fe_app.backend.state())

    def show_state(self, st: ReadingState) -> None:
        app = self.fe_app
        profile = app.current_profile()
        self.query_one("#comfort-profile", Static).update(
            _("Profile: {name}. Clinician ceiling {limit} mA.").format(
                name=profile.name, limit=f"{profile.max_intensity_ma:g}"
            )
        )
        self.query_one("#intensity", Setting).value = _("{value} mA of at most {limit} mA").format(
            value=f"{st.intensity_ma:g}", limit=f"{st.limit_ma:g}"
        )
        self.query_one("#comfort-values", Static).update(
            _("Perception threshold: {threshold}. Comfort maximum: {comfort}.").format(
                threshold=_ma(app.draft_threshold_ma), comfort=_ma(app.draft_comfort_max_ma)
            )
        )

    def on_button_pressed(self, event: Button.Pressed) -> None:
        app = self.fe_app
        st = app.backend.state()
        if event.button.id == "mark-threshold":
            event.stop()
            app.draft_threshold_ma = st.intensity_ma
            app.announce(
                _("perception threshold {value} milliamps, not yet saved").format(
                    value=f"{st.intensity_ma:g}"
                )
            )
        elif event.button.id == "mark-comfort":
            event.stop()
            app.draft_comfort_max_ma = st.intensity_ma
            app.announce(
                _("comfort maximum {value} milliamps, not yet saved").format(
                    value=f"{st.intensity_ma:g}"
                )
            )
        elif event.button.id == "save-comfort":
            event.stop()
            app.save_comfort()
        elif event.button.id == "guided-calibration":
            event.stop()
            self.action_guided_calibration()
        self.show_state(app.backend.state())

    def action_guided_calibration(self) -> None:
        self.app.push_screen(CalibrationPinScreen())  # Escape comes back here
