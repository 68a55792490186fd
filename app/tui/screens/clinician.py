"""The Clinician screens: a PIN, then the ceilings a user cannot raise and the user's sessions
in terminal charts, each with a one-line summary that Tab reaches and self-voicing says."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.widgets import Button, Header, Input, Static

from app.errors import BadInput
from app.i18n import N_, _
from app.reading.backend import HARDWARE_MAX_MA, INTENSITY_STEP_MA
from app.reading.session_charts import Chart, charts_for
from app.tui.messages import SettingChanged
from app.tui.screens.base import FingerEyeScreen
from app.tui.widgets.charts import SessionChart
from app.tui.widgets.controls import ActionButton, Column, KeyHint, Setting


class ClinicianPinScreen(FingerEyeScreen):
    SCREEN_ID = "clinician"
    TITLE_TEXT = N_("Clinician PIN")
    HINT = N_("type the PIN and press Enter")

    def compose(self) -> ComposeResult:
        yield Header(show_clock=False, icon="")
        with Column(id="pin-body"):
            yield Static(_("Clinician access. Type the PIN, then Enter."))
            yield Input(placeholder=_("PIN"), password=True, id="pin", max_length=12)
            yield ActionButton(_("Unlock"), id="unlock")
            yield Static("", id="pin-result")
        yield KeyHint()

    def on_mount(self) -> None:
        super().on_mount()
        setup = self._setup_message()
        if setup:
            self.query_one("#pin-result", Static).update(setup)

    def _setup_message(self) -> str | None:
        """How a clinician sets a PIN, when none is set (a check that knows can tell)."""
        check = getattr(self.fe_app.pin_check, "setup_message", None)
        return check() if callable(check) else None

    def spoken_title(self) -> str:
        setup = self._setup_message()
        return super().spoken_title() + (f". {setup}" if setup else "")

    def on_input_submitted(self, event: Input.Submitted) -> None:
        event.stop()
        self._check()

    def on_button_pressed(self, event: Button.Pressed) -> None:
        if event.button.id == "unlock":
            event.stop()
            self._check()

    def _check(self) -> None:
        field = self.query_one("#pin", Input)
        result = self.fe_app.pin_check.verify(field.value)
        field.value = ""
        self.query_one("#pin-result", Static).update(result.message)
        self.fe_app.announce(result.message)
        if result.ok:
            self.fe_app.clinician_unlocked = True
            self.unlocked()

    def unlocked(self) -> None:
        """What the accepted PIN opens (a subclass opens the guided calibration instead)."""
        self.app.switch_screen(ClinicianScreen())


class ClinicianScreen(FingerEyeScreen):
    SCREEN_ID = "clinician"
    TITLE_TEXT = N_("Clinician")
    HINT = N_("ceilings for the profile in use; Save keeps them")

    def _charts(self, user: str) -> list[Chart]:
        """The user's session charts, where the PIN check can read the session log."""
        series = getattr(self.fe_app.pin_check, "session_series", None)
        return charts_for(series(user)) if callable(series) else []

    def spoken_title(self) -> str:
        title = super().spoken_title()
        charts: list[Chart] = getattr(self, "charts", [])
        if not charts:
            return title
        n = charts[0].total_sessions
        if n == 0:
            return _("{title}. {name}: no sessions logged yet").format(title=title, name=self.user)
        charted = (
            _("{count} session charted below") if n == 1 else _("{count} sessions charted below")
        )
        return f"{title}. {self.user}: {charted.format(count=n)}"

    def compose(self) -> ComposeResult:
        profile = self.fe_app.current_profile()
        self.user = profile.name
        self.charts = self._charts(profile.name)
        self.max_intensity_ma = profile.max_intensity_ma
        self.max_session_minutes = profile.max_session_minutes
        yield Header(show_clock=False, icon="")
        with Column(id="clinician-body"):
            yield Static(_("Profile: {name}").format(name=profile.name), id="clinician-profile")
            yield Setting(_("Maximum intensity"), self._intensity_text(), id="ceiling-ma")
            yield Setting(_("Maximum session"), self._minutes_text(), id="ceiling-minutes")
            yield ActionButton(_("Save ceilings"), id="save-ceilings")
            yield ActionButton(_("Lock"), id="lock", hint=_("leave clinician access"))
            yield Static("", id="clinician-result")
            if self.charts:
                n = self.charts[0].total_sessions
                yield Static(
                    _("Sessions of {name}: {count}").format(name=profile.name, count=n),
                    id="clinician-sessions",
                )
                if n:
                    for chart in self.charts:
                        yield SessionChart(chart)
        yield KeyHint()

    def _intensity_text(self) -> str:
        return f"{self.max_intensity_ma:g} mA"

    def _minutes_text(self) -> str:
        return _("{count} minutes").format(count=self.max_session_minutes)

    def on_setting_changed(self, message: SettingChanged) -> None:
        message.stop()
        if message.setting_id == "ceiling-ma":
            value = self.max_intensity_ma + message.step * INTENSITY_STEP_MA
            self.max_intensity_ma = max(INTENSITY_STEP_MA, min(HARDWARE_MAX_MA, value))
            self.query_one("#ceiling-ma", Setting).value = self._intensity_text()
            self.fe_app.announce(
                _("maximum intensity {value} milliamps").format(value=f"{self.max_intensity_ma:g}")
            )
        elif message.setting_id == "ceiling-minutes":
            value = self.max_session_minutes + message.step * 5
            self.max_session_minutes = max(5, min(240, value))
            self.query_one("#ceiling-minutes", Setting).value = self._minutes_text()
            self.fe_app.announce(
                _("maximum session {count} minutes").format(count=self.max_session_minutes)
            )

    def on_button_pressed(self, event: Button.Pressed) -> None:
        event.stop()
        if event.button.id == "save-ceilings":
            try:
                text = self.fe_app.save_ceilings(self.max_intensity_ma, self.max_session_minutes)
            except BadInput as exc:
                text = _("not saved: {reason}").format(reason=exc)
            self.query_one("#clinician-result", Static).update(text)
            self.fe_app.announce(text)
        elif event.button.id == "lock":
            self.fe_app.clinician_unlocked = False
            self.fe_app.announce(_("clinician access locked"))
            self.app.pop_screen()
