"""The guided calibration screen: behind the clinician PIN, reached from the Comfort screen.

The run itself is :class:`app.reading.calibration.GuidedCalibration` in a worker (the app starts
it); this screen shows and says where it is: the question waiting (a focusable line, so the cursor
and a braille display sit on it), the trial and its current for the clinician, Yes and No buttons
(Y and N too, and the voice's "yes" and "no"), Cancel (Escape) and the emergency stop.
"""

from __future__ import annotations

from typing import ClassVar

from textual.app import ComposeResult
from textual.binding import BindingType
from textual.widgets import Button, Header, Static

from app.i18n import N_, _
from app.reading.calibration import METHODS
from app.tui import keymap
from app.tui.messages import SettingChanged
from app.tui.screens.base import FingerEyeScreen
from app.tui.screens.clinician import ClinicianPinScreen
from app.tui.widgets.controls import ActionButton, Column, HelpLine, KeyHint, Setting

#: The whole cell, or one dot of the six a braille cell has, stimulated alone.
ELECTRODES: tuple[int | None, ...] = (None, 1, 2, 3, 4, 5, 6)
ANSWER_CONTROLS = ("answer-yes", "answer-no", "cancel-calibration", "emergency")
RUNNING = "Running: feel the glove; a question comes after each stimulus."
NOT_STARTED = "Not started. Start calibration begins; the glove stimulates, then asks."


class CalibrationPinScreen(ClinicianPinScreen):
    """The clinician PIN, asked as the Clinician screen asks it, before a guided calibration."""

    SCREEN_ID = "calibration-pin"
    TITLE_TEXT = N_("Clinician PIN for the guided calibration")

    def unlocked(self) -> None:
        self.app.switch_screen(CalibrationScreen())


class PromptLine(HelpLine):
    """The question waiting: focusable, so the terminal's cursor (and BRLTTY) is on it."""

    def show(self, text: str) -> None:
        self.text = text
        self.update(text)


class CalibrationScreen(FingerEyeScreen):
    SCREEN_ID = "calibration"
    TITLE_TEXT = N_("Guided calibration")
    HINT = N_("Y yes, N no, Escape cancels; Control X stops stimulation")

    BINDINGS: ClassVar[list[BindingType]] = [
        *FingerEyeScreen.BINDINGS,
        *keymap.bindings(keymap.CALIBRATION_KEYS),
    ]

    def compose(self) -> ComposeResult:
        profile = self.fe_app.current_profile()
        self.method = METHODS[0]
        self.electrode: int | None = None
        yield Header(show_clock=False, icon="")
        with Column(id="calibration-body"):
            yield Static(
                _(
                    "Profile: {name}. Never above the clinician ceiling of {limit} mA. First the"
                    " perception threshold, then the comfort maximum; a whole-cell result is"
                    " stored in the profile."
                ).format(name=profile.name, limit=f"{profile.max_intensity_ma:g}"),
                id="calibration-about",
            )
            yield Setting(_("Method"), self.method, cycles=True, id="calibration-method")
            yield Setting(
                _("Electrode"), _electrode_text(None), cycles=True, id="calibration-electrode"
            )
            yield ActionButton(_("Start calibration"), id="start-calibration")
            yield PromptLine(NOT_STARTED)
            yield Static("", id="calibration-trial")
            yield ActionButton(_("Yes"), id="answer-yes", hint=_("key Y"))
            yield ActionButton(_("No"), id="answer-no", hint=_("key N"))
            yield ActionButton(_("Cancel"), id="cancel-calibration", hint=_("key Escape"))
            yield ActionButton(_("Emergency stop"), id="emergency", hint=_("keys Control X or F12"))
            yield Static("", id="calibration-result")
        yield KeyHint()

    # -- what the run reports (the app passes its messages on) ---------------------------------

    def show_prompt(self, text: str, trial: int, level_ma: float) -> bool:
        """Show the question; True when focus moved to it (its arrival then says it)."""
        phase = _("comfort") if "comfortable" in text.lower() else _("threshold")
        where = (
            _("the whole cell")
            if self.electrode is None
            else _("dot {dot}").format(dot=self.electrode)
        )
        self.query_one("#calibration-trial", Static).update(
            _("Trial {number} ({phase}): {level} mA on {where}.").format(
                number=trial, phase=phase, level=f"{level_ma:.2f}", where=where
            )
        )
        line = self.query_one(PromptLine)
        line.show(text)
        # Focus goes to the question, unless the user answers with the buttons.
        focused = self.focused
        if focused is line or (focused is not None and focused.id in ANSWER_CONTROLS):
            return False
        line.focus()
        return True

    def show_running(self) -> None:
        self.query_one(PromptLine).show(RUNNING)

    def show_result(self, text: str) -> None:
        self.query_one(PromptLine).show(text)
        self.query_one("#calibration-result", Static).update(text)

    # -- keys and controls ---------------------------------------------------------------------

    def action_answer(self, yes: bool) -> None:
        self.fe_app.answer_calibration(yes, "key")

    def action_cancel_or_back(self) -> None:
        if self.fe_app.calibration_running:
            self.fe_app.cancel_calibration()
        else:
            self.fe_app.action_go_back()

    def on_setting_changed(self, message: SettingChanged) -> None:
        message.stop()
        if message.setting_id not in ("calibration-method", "calibration-electrode"):
            return
        if self.fe_app.calibration_running:
            self.fe_app.announce(_("not during a run: cancel it first"))
            return
        step = message.step or 1
        if message.setting_id == "calibration-method":
            i = METHODS.index(self.method)
            self.method = METHODS[(i + step) % len(METHODS)]
            self.query_one("#calibration-method", Setting).value = self.method
            self.fe_app.announce(_("method {method}").format(method=self.method))
            return
        i = ELECTRODES.index(self.electrode)
        self.electrode = ELECTRODES[(i + step) % len(ELECTRODES)]
        text = _electrode_text(self.electrode)
        self.query_one("#calibration-electrode", Setting).value = text
        self.fe_app.announce(_("electrode {electrode}").format(electrode=text))

    def on_button_pressed(self, event: Button.Pressed) -> None:
        button = event.button.id
        if button == "emergency":
            return  # the app's handler stops the glove
        event.stop()
        app = self.fe_app
        if button == "start-calibration":
            app.begin_calibration(self.method, self.electrode)
        elif button in ("answer-yes", "answer-no"):
            app.answer_calibration(button == "answer-yes", "key")
        elif button == "cancel-calibration":
            if app.calibration_running:
                app.cancel_calibration()
            else:
                app.announce(_("no calibration is running"))

    def on_unmount(self) -> None:
        # Leaving the screen (F2, F4 ...) ends the run: nobody would hear its questions.
        if self.fe_app.calibration_running:
            self.fe_app.cancel_calibration()


def _electrode_text(electrode: int | None) -> str:
    if electrode is None:
        return _("whole cell, stored in the profile")
    return _("dot {dot} alone, kept in the session log").format(dot=electrode)
