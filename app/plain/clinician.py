"""The plain mode's clinician commands, behind the clinician PIN: ceilings, chart summaries
and the guided calibration (one line in, lines out, as the rest of app/plain/app.py).

A mixin of :class:`app.plain.PlainApp`; the same seams and the same shared pieces as the TUI's
Clinician and calibration screens (app/reading/commands.py, app/reading/calibration.py,
app/reading/session_charts.py).
"""

from __future__ import annotations

import contextlib
import getpass
import threading
from typing import TextIO

from app.errors import BadInput
from app.reading import commands
from app.reading.announcer import Announcer
from app.reading.backend import CalibrationHost, ReadingBackend
from app.reading.calibration import METHODS, GuidedCalibration, finish
from app.reading.clinician import PinCheck
from app.reading.profiles import ProfileSource
from app.reading.session_charts import charts_for

#: What a line may say while a guided calibration runs, beyond its answers.
_DURING_CALIBRATION = frozenset(
    {"stop", "x", "halt", "status", "where", "help", "voice", "self-voicing", "talk", "listen"}
)
_YES = frozenset({"y", "yes", "j", "yeah"})
_NO = frozenset({"n", "no", "nope"})
_CANCEL = frozenset({"cancel", "escape", "q"})


class ClinicianCommands:
    """``clinician``, ``ceiling``, ``session``, ``lock``, ``charts``, ``calibrate`` and the
    answers of a running calibration."""

    backend: ReadingBackend
    profiles: ProfileSource
    pin_check: PinCheck
    announcer: Announcer
    profile_name: str
    screen: str
    threshold_ma: float | None
    comfort_max_ma: float | None
    _in: TextIO | None
    _out: TextIO | None

    clinician_unlocked = False
    calibration: GuidedCalibration | None = None
    calibration_present_s = 0.5  # each stimulus of a guided calibration

    def line(self, text: str, speak: bool = True, interrupt: bool = True) -> None:
        raise NotImplementedError  # PlainApp's

    def clinician(self) -> None:
        self.screen = "clinician"
        self.clinician_unlocked = False  # `clinician` always asks, as the TUI's F5 does
        if self._unlock():
            p = self.profiles.get(self.profile_name)
            self.line(
                f"Ceilings of {p.name}: {p.max_intensity_ma:g} milliamps, "
                f"{p.max_session_minutes} minutes. ceiling MA, session MINUTES, charts, "
                "calibrate, lock."
            )

    def _unlock(self) -> bool:
        """Clinician access: already given (until lock), or the PIN asked for now."""
        if self.clinician_unlocked:
            return True
        check = getattr(self.pin_check, "setup_message", None)
        setup = check() if callable(check) else None
        if setup:  # no PIN to ask for: say how a clinician sets one instead
            self.line(setup)
            return False
        self.line("Clinician PIN:")
        pin = self._read_secret()
        result = self.pin_check.verify(pin)
        self.clinician_unlocked = result.ok
        self.line(result.message)
        return result.ok

    def charts(self) -> None:
        """The Clinician screen's chart summaries, one line each (behind the PIN)."""
        if not self._unlock():
            return
        series = getattr(self.pin_check, "session_series", None)
        if not callable(series):
            self.line("no session log on this device: nothing to chart")
            return
        user = self.profile_name
        charts = charts_for(series(user))
        n = charts[0].total_sessions if charts else 0
        if not n:
            self.line(f"{user}: no sessions logged yet")
            return
        self.line(f"Sessions of {user}: {n}, oldest first.")
        for chart in charts:
            self.line(chart.summary, interrupt=False)

    # -- the guided calibration ----------------------------------------------------------------

    def calibrate(self, arg: str) -> None:
        """Start a guided calibration for the profile in use (behind the clinician PIN)."""
        if self.calibration is not None:
            self.line("the calibration is running already")
            return
        method, electrode = _calibration_args(arg)
        backend = self.backend
        if not isinstance(backend, CalibrationHost):
            self.line("guided calibration is not possible with this reading backend")
            return
        if not self._unlock():
            return
        self.screen = "comfort"
        profile = self.profiles.get(self.profile_name)

        def prompt(text: str) -> None:  # the run's thread
            self.line(f"trial {run.trial_number}, {run.level_ma:.2f} mA: {text}", speak=False)
            self.announcer.say(text)  # the question only: the level is for the clinician's eye

        run = GuidedCalibration(
            backend,
            profile,
            method,
            electrode,
            on_prompt=prompt,
            present_s=self.calibration_present_s,
        )
        self.calibration = run
        self.line(
            f"Guided calibration of {profile.name}, {method}, "
            f"{'whole cell' if electrode is None else f'dot {electrode} alone'}, never above "
            f"{profile.max_intensity_ma:g} milliamps. After each stimulus type y or n; "
            "cancel ends it; x is the emergency stop."
        )
        threading.Thread(
            target=self._run_calibration, args=(run,), name="guided-calibration", daemon=True
        ).start()

    def _run_calibration(self, run: GuidedCalibration) -> None:
        try:
            text, profile = finish(run.run(), self.profiles, self.profile_name, self.pin_check)
            if profile is not None:
                self.threshold_ma, self.comfort_max_ma = (
                    profile.threshold_ma,
                    profile.comfort_max_ma,
                )
                self.backend.apply(profile.reading_settings())
        except Exception as exc:  # the user must hear that it ended, whatever happened
            text = f"Guided calibration failed: {exc}; nothing was stored."
        finally:
            self.calibration = None
        self.line(text, interrupt=False)

    def _calibration_line(self, word: str) -> bool:
        """A line typed while a calibration runs; True when it was handled here."""
        run = self.calibration
        if run is None:
            return False
        if word in _YES or word in _NO:
            if not run.answer(word in _YES, "key"):
                self.line("wait for the question")
            return True
        if word in _CANCEL:
            run.cancel("cancel")
            return True
        if word in ("quit", "exit"):
            return False  # quit ends the run on its way out
        if word in _DURING_CALIBRATION:
            return False
        self.line("the guided calibration is running: type y or n, cancel ends it")
        return True

    def _end_calibration(self) -> None:
        run = self.calibration
        if run is not None:
            run.cancel("cancel")
            run.done.wait(3.0)

    def _read_secret(self) -> str:
        stream = self._in
        if stream is not None and stream.isatty():
            with contextlib.suppress(OSError):  # the PIN is not echoed on a real terminal
                return getpass.getpass(prompt="", stream=self._out)
        return (stream.readline() if stream is not None else "").strip()

    def set_ceiling(self, intensity_ma: float | None = None, minutes: int | None = None) -> None:
        if not self.clinician_unlocked:
            self.line("ceilings need clinician access: type clinician")
            return
        # clinician_unlocked: the PIN was given
        updated = commands.save_ceilings(self.profiles, self.profile_name, intensity_ma, minutes)
        self.backend.apply(updated.reading_settings())
        self.line(commands.ceilings_phrase(updated))

    def lock(self) -> None:
        self.clinician_unlocked = False
        self.line("clinician access locked")


def _calibration_args(arg: str) -> tuple[str, int | None]:
    """``calibrate [staircase|bisection] [dot N]``: the method and the dot (None: whole cell)."""
    method, electrode = METHODS[0], None
    words = arg.lower().split()
    for word in words:
        if word in METHODS:
            method = word
        elif word.isdigit() and 1 <= int(word) <= 6:
            electrode = int(word)
        elif word != "dot":
            raise BadInput(
                f"calibrate {arg!r}: give staircase or bisection, and dot 1-6 for one dot"
            )
    return method, electrode
