"""Comfort calibration: perception threshold and comfort maximum, per user or per electrode.

Two methods, both safe by construction (the intensity only ever climbs in small steps from below
and never above the clinician's ceiling):

* ``staircase``: the adaptive 1-up/2-down rule of Levitt (1971). For the threshold, two "felt it"
  in a row lower the current and one "did not" raises it, which converges on the 70.7 % point of
  the psychometric function. For the comfort maximum the rule is mirrored: two "comfortable" in a
  row raise it, one "too strong" lowers it, converging on a level judged comfortable 70.7 % of
  the time. The step halves at each reversal; the estimate is the mean of the last reversals.
* ``bisection``: climb in coarse steps until the answer changes, then halve the bracket.
"""

from __future__ import annotations

import json
import sqlite3
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

from app.i18n import N_, _
from app.sessions.access import ClinicianAccess
from app.sessions.errors import CalibrationAborted
from app.sessions.repository import clinician as repo
from app.sessions.stimulator import STOP_WORDS, AnswerSource, Stimulator
from profiles.db import transaction

FULL_CELL = 0b0011_1111  # dots 1-6: the whole fingertip for a whole-cell calibration
FELT_PROMPT = N_("Did you feel it? Yes or no.")  # translated when asked (``_``)
COMFORT_PROMPT = N_("Is it comfortable? Yes or no.")


@dataclass(frozen=True)
class Trial:
    phase: str  # "threshold" or "comfort"
    intensity_ma: float
    answer: str
    response_s: float


@dataclass
class Staircase:
    """An adaptive up-down staircase on a yes/no answer (Levitt 1971)."""

    start_ma: float
    step_ma: float
    floor_ma: float
    ceiling_ma: float
    # The direction two "positive" answers in a row move the level: -1 for a threshold
    # ("felt it" twice -> weaker), +1 for a comfort maximum ("comfortable" twice -> stronger).
    positive_moves: int = -1
    min_step_ma: float = 0.05
    reversals_needed: int = 8
    discard_reversals: int = 2
    max_trials: int = 80
    level_ma: float = field(init=False)
    reversals: list[float] = field(default_factory=list)
    trials: int = 0
    _run: int = 0
    _last_move: int = 0

    def __post_init__(self) -> None:
        self.level_ma = min(self.ceiling_ma, max(self.floor_ma, self.start_ma))

    @property
    def done(self) -> bool:
        return len(self.reversals) >= self.reversals_needed or self.trials >= self.max_trials

    @property
    def converged(self) -> bool:
        return len(self.reversals) >= self.reversals_needed

    def update(self, positive: bool) -> None:
        self.trials += 1
        if positive:
            self._run += 1
            if self._run < 2:
                return
            move = self.positive_moves
        else:
            move = -self.positive_moves
        self._run = 0
        if self._last_move and move != self._last_move:
            self.reversals.append(self.level_ma)
            self.step_ma = max(self.min_step_ma, self.step_ma / 2)
        self._last_move = move
        self.level_ma = min(
            self.ceiling_ma, max(self.floor_ma, self.level_ma + move * self.step_ma)
        )

    @property
    def estimate_ma(self) -> float:
        usable = self.reversals[self.discard_reversals :] or self.reversals
        return sum(usable) / len(usable) if usable else self.level_ma


@dataclass(frozen=True)
class CalibrationResult:
    threshold_ma: float
    comfort_max_ma: float
    electrode: int | None  # a dot number 1-8, or None for the whole cell
    method: str
    converged: bool
    trials: tuple[Trial, ...]

    def as_profile_fields(self) -> dict[str, float]:
        """What the user's profile keeps (the intensity then lives between the two)."""
        return {
            "perception_threshold_ma": round(self.threshold_ma, 3),
            "comfort_max_ma": round(self.comfort_max_ma, 3),
        }

    def clamp_ma(self, intensity_ma: float) -> float:
        return min(self.comfort_max_ma, max(self.threshold_ma, intensity_ma))


class _Session:
    """One calibration run: presents stimuli, asks, records trials, stops safely."""

    def __init__(
        self,
        stimulator: Stimulator,
        answers: AnswerSource,
        electrode: int | None,
        present_s: float,
        on_trial: Callable[[Trial], None] | None,
    ) -> None:
        self.stim = stimulator
        self.answers = answers
        self.electrode = electrode
        self.cell = FULL_CELL if electrode is None else 1 << (electrode - 1)
        self.present_s = present_s
        self.on_trial = on_trial
        self.trials: list[Trial] = []

    def probe(self, phase: str, intensity_ma: float) -> bool:
        self.stim.set_intensity_ma(intensity_ma, self.electrode)
        self.stim.present_cell(self.cell, self.present_s)
        prompt = FELT_PROMPT if phase == "threshold" else COMFORT_PROMPT
        answer = self.answers.ask(_(prompt), ("yes", "no"))
        if answer.text in STOP_WORDS:
            raise CalibrationAborted("calibration stopped")
        trial = Trial(phase, round(intensity_ma, 4), answer.text, answer.response_s)
        self.trials.append(trial)
        if self.on_trial is not None:
            self.on_trial(trial)
        return answer.text == "yes"

    def staircase(
        self, phase: str, start_ma: float, step_ma: float, floor_ma: float, ceiling_ma: float
    ) -> tuple[float, bool]:
        s = Staircase(
            start_ma,
            step_ma,
            floor_ma,
            ceiling_ma,
            positive_moves=-1 if phase == "threshold" else 1,
        )
        while not s.done:
            s.update(self.probe(phase, s.level_ma))
        return s.estimate_ma, s.converged

    def bisection(
        self,
        phase: str,
        start_ma: float,
        step_ma: float,
        ceiling_ma: float,
        tolerance_ma: float = 0.05,
    ) -> tuple[float, bool]:
        # For the threshold, "yes" (felt) ends the climb; for comfort, "no" (too strong) does.
        changes = (lambda yes: yes) if phase == "threshold" else (lambda yes: not yes)
        below, level = None, start_ma
        while not changes(self.probe(phase, level)):
            below = level
            if level >= ceiling_ma:
                return ceiling_ma, False
            level = min(ceiling_ma, level + step_ma)
        above = level
        low = below if below is not None else max(0.0, start_ma - step_ma)
        while above - low > tolerance_ma:
            mid = (low + above) / 2
            if changes(self.probe(phase, mid)):
                above = mid
            else:
                low = mid
        # A threshold is the weakest felt level; a comfort maximum the strongest comfortable one.
        return (above if phase == "threshold" else low), True


def calibrate(
    stimulator: Stimulator,
    answers: AnswerSource,
    ceiling_ma: float,
    electrode: int | None = None,
    method: str = "staircase",
    start_ma: float = 0.2,
    step_ma: float = 0.4,
    present_s: float = 0.5,
    on_trial: Callable[[Trial], None] | None = None,
) -> CalibrationResult:
    """Find the perception threshold and then the comfort maximum; stimulation ends either way.

    ``ceiling_ma`` is the clinician's safe ceiling: no stimulus is ever stronger.
    """
    if method not in ("staircase", "bisection"):
        raise ValueError(f"unknown calibration method {method!r}")
    if not 0 < ceiling_ma <= 10.0:
        raise ValueError("the ceiling must be above 0 and at most 10 mA (the output stage's limit)")
    if electrode is not None and not 1 <= electrode <= 8:
        raise ValueError(f"electrode {electrode} is not a dot number 1-8")
    run = _Session(stimulator, answers, electrode, present_s, on_trial)
    try:
        if method == "staircase":
            threshold, ok1 = run.staircase("threshold", start_ma, step_ma, 0.0, ceiling_ma)
            comfort, ok2 = run.staircase("comfort", threshold, step_ma / 2, threshold, ceiling_ma)
        else:
            threshold, ok1 = run.bisection("threshold", start_ma, step_ma, ceiling_ma)
            comfort, ok2 = run.bisection("comfort", threshold, step_ma / 2, ceiling_ma)
    finally:
        stimulator.set_intensity_ma(0.0, electrode)
        stimulator.stop()
    comfort = max(comfort, threshold)
    return CalibrationResult(threshold, comfort, electrode, method, ok1 and ok2, tuple(run.trials))


def store_calibration(
    conn: sqlite3.Connection,
    user: str,
    result: CalibrationResult,
    access: ClinicianAccess,
    actor: str = "clinician",
) -> int:
    """Keep the result (with every trial) and audit it; returns the calibration's id."""
    with transaction(conn):
        calibration_id = repo.add_calibration(
            conn,
            user,
            result.electrode,
            result.method,
            result.threshold_ma,
            result.comfort_max_ma,
            json.dumps([asdict(t) for t in result.trials]),
            time.time(),
        )
        access._audit(
            actor,
            "calibration",
            user,
            {"electrode": result.electrode, **result.as_profile_fields(), "method": result.method},
        )
    return calibration_id


def latest_calibrations(conn: sqlite3.Connection, user: str) -> dict[int | None, dict[str, float]]:
    """The newest threshold and comfort maximum per electrode (None: the whole cell)."""
    out: dict[int | None, dict[str, float]] = {}
    for electrode, threshold_ma, comfort_max_ma in repo.calibration_rows(conn, user):
        out[electrode] = {"perception_threshold_ma": threshold_ma, "comfort_max_ma": comfort_max_ma}
    return out


def clamp_to_calibration(
    conn: sqlite3.Connection, user: str, intensity_ma: float, electrode: int | None = None
) -> float:
    """An intensity kept between the user's threshold and comfort maximum (per electrode if
    calibrated, else the whole cell's); unchanged when the user was never calibrated."""
    cal = latest_calibrations(conn, user)
    limits = cal.get(electrode) or cal.get(None)
    if limits is None:
        return intensity_ma
    return min(limits["comfort_max_ma"], max(limits["perception_threshold_ma"], intensity_ma))
