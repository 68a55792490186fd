"""The guided calibration as the TUI and the plain mode run it: on the backend's glove, answered
by keys or voice, stored as an audited clinician change.

One :class:`GuidedCalibration` is one run of :func:`app.sessions.calibration.calibrate` (the same
staircase or bisection as ``fingereye sessions calibrate``) on the glove the backend lends it
(:meth:`app.reading.backend.CalibrationHost.calibrating`). :meth:`GuidedCalibration.run` blocks, so
the UI calls it in a worker thread; answers come in from any thread through :meth:`put` (keys,
the voice's "yes"/"no" via the backend, "stop" from the emergency stop). Storing the result
(:func:`store_outcome`) is the UI's job once the run is over and the clinician's PIN was given.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from app.errors import BadInput
from app.i18n import N_, _
from app.reading.backend import CalibrationHost, CalibrationUnavailable
from app.reading.phrases import milliamps
from app.reading.profiles import ProfileSource, TuiProfile
from app.sessions.calibration import CalibrationResult, Trial, calibrate
from app.sessions.errors import CalibrationAborted
from app.sessions.stimulator import STOP_WORDS, Answer, QueuedAnswers, Stimulator
from drivers.glove.errors import GloveError

log = logging.getLogger(__name__)

METHODS = ("staircase", "bisection")
ANSWER_TIMEOUT_S = 120.0  # as the session package's QueuedAnswers: an unattended run ends
NOTHING_STORED = N_("nothing was stored")


@dataclass(frozen=True)
class CalibrationOutcome:
    """How a run ended: a result to store, or why there is none (said to the user)."""

    result: CalibrationResult | None
    message: str
    stopped_by: str = ""  # "cancel", "emergency", "timeout", "glove", "error" when no result


@dataclass(frozen=True)
class StoredCalibration:
    # The profile as saved (threshold, comfort maximum, clamped intensity); None for one dot's
    # calibration, which only the session log keeps (the profile holds the whole cell's limits).
    profile: TuiProfile | None
    previous_intensity_ma: float
    calibration_id: int | None  # the session log's calibrations row (None: no log here)
    electrode: int | None = None

    def phrase(self) -> str:
        p = self.profile
        if p is None:
            if self.calibration_id is None:
                return _("Not kept: no session log on this device keeps dot {dot}'s.").format(
                    dot=self.electrode
                )
            return _(
                "Kept for dot {dot} in the session log; the profile keeps the whole cell's limits."
            ).format(dot=self.electrode)
        moved = (
            _(", was {milliamps}").format(milliamps=milliamps(self.previous_intensity_ma))
            if p.intensity_ma != self.previous_intensity_ma
            else ""
        )
        return _("Saved to profile {name}; its intensity is {milliamps}{moved}.").format(
            name=p.name, milliamps=milliamps(p.intensity_ma), moved=moved
        )


class _Level:
    """The backend's stimulator, remembering the current last asked for (shown with a trial)."""

    def __init__(self, inner: Stimulator, on_level: Callable[[float], None]) -> None:
        self.inner = inner
        self.on_level = on_level

    def set_intensity_ma(self, intensity_ma: float, electrode: int | None = None) -> None:
        self.inner.set_intensity_ma(intensity_ma, electrode)
        if intensity_ma > 0:
            self.on_level(intensity_ma)

    def present_cell(self, cell: int, duration_s: float) -> None:
        self.inner.present_cell(cell, duration_s)

    def stop(self) -> None:
        self.inner.stop()


class GuidedCalibration:
    """One guided calibration of the whole cell (or one dot), for ``profile`` up to its
    clinician ceiling.

    Args:
        backend: lends the glove (``calibrating``) and routes voice answers to :meth:`put`.
        profile: whose calibration; its maximum intensity is the run's ceiling, its phase width
            and pulse rate the waveform (a threshold depends on it).
        on_prompt: a question to say and show ("Did you feel it? Yes or no."); any thread.
        on_trial: each answered trial (its number from 1, the trial); any thread.
        present_s: how long each stimulus lasts.
    """

    def __init__(
        self,
        backend: CalibrationHost,
        profile: TuiProfile,
        method: str = "staircase",
        electrode: int | None = None,
        *,
        on_prompt: Callable[[str], None] = lambda _text: None,
        on_trial: Callable[[int, Trial], None] = lambda _n, _trial: None,
        present_s: float = 0.5,
        timeout_s: float = ANSWER_TIMEOUT_S,
    ) -> None:
        if method not in METHODS:
            raise ValueError(f"unknown calibration method {method!r}")
        self.backend = backend
        self.profile = profile
        self.method = method
        if electrode is not None and not 1 <= electrode <= 8:
            raise ValueError(f"electrode {electrode} is not a dot number 1-8")
        self.electrode = electrode  # a dot stimulated alone, or None for the whole cell
        self.ceiling_ma = profile.max_intensity_ma
        self.present_s = present_s
        self._on_prompt = on_prompt
        self._on_trial = on_trial
        self._queue = QueuedAnswers(self._asked, timeout_s)
        self._lock = threading.Lock()
        self._waiting = False
        self._stopped_by = ""
        self._trials = 0
        self.level_ma = 0.0  # the current of the stimulus being judged
        self.done = threading.Event()

    @property
    def trial_number(self) -> int:
        """The trial the waiting (or next) question is about, from 1."""
        return self._trials + 1

    # -- answers, from any thread -------------------------------------------------------------

    @property
    def waiting(self) -> bool:
        """Whether a question waits for its answer now."""
        with self._lock:
            return self._waiting

    def put(self, text: str, via: str = "key") -> None:
        """An answer ("yes", "no", "y", "n") or "stop" (cancel; the emergency stop's via)."""
        word = text.strip().lower()
        if word in STOP_WORDS:
            self.cancel(via if via in ("emergency", "timeout") else "cancel")
            return
        self._queue.put(word, via)

    def answer(self, yes: bool, via: str = "key") -> bool:
        """Yes or no for the question waiting; False (ignored) when none waits yet."""
        if not self.waiting:
            return False
        self._queue.put("yes" if yes else "no", via)
        return True

    def cancel(self, why: str = "cancel") -> None:
        """End the run (stimulation off, nothing stored); safe from any thread, more than once."""
        with self._lock:
            if not self._stopped_by:
                self._stopped_by = why
        self._queue.put("stop", why)

    # -- the run (a worker thread) ------------------------------------------------------------

    def _asked(self, prompt: str) -> None:
        # QueuedAnswers calls this after dropping stale answers, just before it waits: a cancel
        # that came while it dropped them is put back, so it is never lost.
        with self._lock:
            self._waiting = True
            stopped_by = self._stopped_by
        if stopped_by:
            self._queue.put("stop", stopped_by)
            return
        self._on_prompt(prompt)

    def ask(self, prompt: str, choices: Sequence[str] | None = None) -> Answer:
        """The answer source calibrate() asks; a cancel given during a stimulus still counts."""
        try:
            if self._stopped_by:
                return Answer("stop", self._stopped_by, 0.0)
            answer = self._queue.ask(prompt, choices)
        finally:
            with self._lock:
                self._waiting = False
        if answer.text in STOP_WORDS:
            with self._lock:
                self._stopped_by = self._stopped_by or answer.via
        return answer

    def _trial(self, trial: Trial) -> None:
        self._trials += 1
        self._on_trial(self._trials, trial)

    def _set_level(self, level_ma: float) -> None:
        self.level_ma = level_ma

    def run(self) -> CalibrationOutcome:
        """Calibrate (blocks until the last answer); stimulation is off however it ends."""
        try:
            return self._run()
        finally:
            self.done.set()

    def _run(self) -> CalibrationOutcome:
        p = self.profile
        try:
            with self.backend.calibrating(
                self.ceiling_ma, self, p.phase_width_us, p.pulse_rate_hz
            ) as stimulator:
                result = calibrate(
                    _Level(stimulator, self._set_level),
                    self,
                    self.ceiling_ma,
                    self.electrode,
                    self.method,
                    present_s=self.present_s,
                    on_trial=self._trial,
                )
        except CalibrationAborted:
            why = self._stopped_by or "cancel"
            return CalibrationOutcome(None, _stopped_phrase(why), why)
        except GloveError as exc:
            # The emergency stop (latched) or a fault ended a stimulus: the glove says which.
            why = "emergency" if self._stopped_by == "emergency" else "glove"
            text = (
                _stopped_phrase(why)
                if why == "emergency"
                else _wrap(_("stopped: {reason}").format(reason=exc))
            )
            return CalibrationOutcome(None, text, why)
        except CalibrationUnavailable as exc:
            return CalibrationOutcome(
                None,
                _("Guided calibration is not possible here: {reason}.").format(reason=exc),
                "error",
            )
        converged = (
            "" if result.converged else " " + _("It did not fully converge: repeat it if unsure.")
        )
        f = result.as_profile_fields()
        threshold = milliamps(f["perception_threshold_ma"])
        comfort = milliamps(f["comfort_max_ma"])
        if result.electrode is None:
            done = _(
                "Calibration done: perception threshold {threshold}, comfort maximum {comfort},"
                " {trials} trials."
            )
        else:
            done = _(
                "Calibration of dot {dot} done: perception threshold {threshold}, comfort"
                " maximum {comfort}, {trials} trials."
            )
        text = done.format(
            dot=result.electrode, threshold=threshold, comfort=comfort, trials=len(result.trials)
        )
        return CalibrationOutcome(result, text + converged)


def _wrap(what: str) -> str:
    return _("Guided calibration {what}; {nothing_stored}.").format(
        what=what, nothing_stored=_(NOTHING_STORED)
    )


def _stopped_phrase(why: str) -> str:
    return _wrap(
        {
            "emergency": _("stopped by the emergency stop"),
            "timeout": _("stopped: no answer for 2 minutes"),
        }.get(why, _("cancelled"))
    )


def store_outcome(
    result: CalibrationResult, profiles: ProfileSource, profile_name: str, log_store: object
) -> StoredCalibration:
    """Keep a finished calibration as the CLI does, only after the clinician's PIN was given.

    The calibration (every trial) goes to the session log with an audit entry where the PIN
    check can write it (``store_calibration``); the profile gets the threshold and comfort
    maximum as a clinician change, and its intensity is clamped between the two; one dot's
    calibration stays in the log only, as ``fingereye sessions calibrate --electrode`` keeps it.
    Raises ``BadInput`` when the profile store refuses.
    """
    keep = getattr(log_store, "store_calibration", None)
    calibration_id = keep(profile_name, result) if callable(keep) else None
    old = profiles.get(profile_name)
    if result.electrode is not None:  # as the CLI: one dot's limits stay in the log only
        return StoredCalibration(None, old.intensity_ma, calibration_id, result.electrode)
    fields = result.as_profile_fields()
    threshold_ma, comfort_ma = fields["perception_threshold_ma"], fields["comfort_max_ma"]
    intensity_ma = round(min(comfort_ma, max(threshold_ma, old.intensity_ma)), 3)
    new = old.replace(
        threshold_ma=threshold_ma, comfort_max_ma=comfort_ma, intensity_ma=intensity_ma
    )
    profiles.save(new, clinician=True)
    return StoredCalibration(profiles.get(profile_name), old.intensity_ma, calibration_id)


def finish(
    outcome: CalibrationOutcome, profiles: ProfileSource, profile_name: str, log_store: object
) -> tuple[str, TuiProfile | None]:
    """What to say when a run is over, and the profile as now stored (None: nothing stored)."""
    if outcome.result is None:
        return outcome.message, None
    try:
        stored = store_outcome(outcome.result, profiles, profile_name, log_store)
    except BadInput as exc:
        return f"{outcome.message} " + _("Not saved: {reason}").format(reason=exc), None
    return f"{outcome.message} {stored.phrase()}", stored.profile
