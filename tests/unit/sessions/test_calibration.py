"""Comfort calibration against a simulated participant: where it lands, and that it is safe."""

from __future__ import annotations

import itertools
import sqlite3
import time

import pytest

from app.sessions.access import ClinicianAccess
from app.sessions.calibration import (
    FULL_CELL,
    Staircase,
    calibrate,
    clamp_to_calibration,
    latest_calibrations,
    store_calibration,
)
from app.sessions.errors import CalibrationAborted
from app.sessions.simulated import SimulatedParticipant
from app.sessions.stimulator import Answer, KeyboardAnswers, voice_answers


@pytest.mark.parametrize("seed", range(6))
def test_staircase_finds_threshold_and_comfort_of_the_participant(seed: int) -> None:
    p = SimulatedParticipant(threshold_ma=1.6, comfort_max_ma=4.2, spread_ma=0.1, seed=seed)
    result = calibrate(p, p, ceiling_ma=8.0)
    # 1-up/2-down tracks the 70.7 % point: a little above the 50 % threshold...
    assert 1.5 <= result.threshold_ma <= 1.9  # the 70.7 % point is 1.69 mA
    # ... and, mirrored, a little below the level that starts to feel too strong.
    assert 3.75 <= result.comfort_max_ma <= 4.35  # judged comfortable 70.7 %: 4.11 mA
    assert result.converged
    assert p.max_intensity_seen_ma <= 8.0
    assert p.intensity_ma == 0.0 and p.stops >= 1  # stimulation ends with the calibration
    assert result.clamp_ma(10.0) == result.comfort_max_ma
    assert result.clamp_ma(0.1) == result.threshold_ma


def test_the_current_climbs_gently_and_never_passes_the_ceiling() -> None:
    p = SimulatedParticipant(threshold_ma=2.0, comfort_max_ma=9.5, seed=3)
    result = calibrate(p, p, ceiling_ma=5.0)
    levels = [ma for _cell, ma in p.presented]
    assert max(levels) <= 5.0
    rises = [b - a for a, b in itertools.pairwise(levels) if b > a]
    assert max(rises) <= 0.4 + 1e-9  # no jump bigger than the first step
    assert result.comfort_max_ma <= 5.0


def test_bisection_also_brackets_the_participant() -> None:
    p = SimulatedParticipant(threshold_ma=1.2, comfort_max_ma=3.3, spread_ma=0.03, seed=1)
    result = calibrate(p, p, ceiling_ma=8.0, method="bisection")
    assert result.threshold_ma == pytest.approx(1.2, abs=0.15)
    assert result.comfort_max_ma == pytest.approx(3.3, abs=0.15)
    assert max(ma for _c, ma in p.presented) < 3.3 + 0.3


def test_one_electrode_is_calibrated_with_its_own_dot() -> None:
    p = SimulatedParticipant(seed=2)
    result = calibrate(p, p, ceiling_ma=6.0, electrode=4)
    assert {cell for cell, _ma in p.presented} == {1 << 3}
    assert result.electrode == 4
    p2 = SimulatedParticipant(seed=2)
    calibrate(p2, p2, ceiling_ma=6.0)
    assert {cell for cell, _ma in p2.presented} == {FULL_CELL}


def test_stop_answer_aborts_and_stimulation_ends() -> None:
    glove = SimulatedParticipant()
    lines = iter(["n", "n", "q"])
    with pytest.raises(CalibrationAborted):
        calibrate(glove, KeyboardAnswers(lambda: next(lines)), ceiling_ma=5.0)
    assert glove.intensity_ma == 0.0 and glove.stops == 1


def test_keyboard_and_voice_answers() -> None:
    spoken: list[str] = []
    keys = iter(["maybe", "y"])  # not an answer: asked again
    answer = KeyboardAnswers(lambda: next(keys), spoken.append).ask("Felt it?", ("yes", "no"))
    assert (answer.text, answer.via) == ("yes", "key")
    assert spoken == ["Felt it?", "Please answer yes or no."]
    blank = iter(["", "n"])  # a stray Enter is no answer at all
    assert KeyboardAnswers(lambda: next(blank)).ask("Comfortable?", ("yes", "no")).text == "no"
    words = iter(["nope"])
    assert voice_answers(lambda: next(words)).ask("Felt it?", ("yes", "no")) == Answer(
        "no", "voice", pytest.approx(0.0, abs=0.5)
    )


def test_staircase_rule_is_one_up_two_down() -> None:
    s = Staircase(start_ma=1.0, step_ma=0.2, floor_ma=0.0, ceiling_ma=5.0)
    s.update(True)
    assert s.level_ma == 1.0  # one "felt" is not enough to go down
    s.update(True)
    assert s.level_ma == pytest.approx(0.8)
    s.update(False)  # one "not felt" goes up at once: a reversal, the step halves
    assert s.level_ma == pytest.approx(0.9) and s.reversals == [pytest.approx(0.8)]


def test_results_are_stored_per_electrode_and_audited(conn: sqlite3.Connection) -> None:
    access = ClinicianAccess(conn)
    for electrode in (None, 2):
        p = SimulatedParticipant(threshold_ma=1.0 + (electrode or 0), seed=5)
        store_calibration(conn, "ana", calibrate(p, p, ceiling_ma=8.0, electrode=electrode), access)
    cal = latest_calibrations(conn, "ana")
    assert set(cal) == {None, 2}
    assert cal[2]["perception_threshold_ma"] > cal[None]["perception_threshold_ma"]
    trials = conn.execute("SELECT trials_json FROM calibrations").fetchone()[0]
    assert '"phase": "threshold"' in trials
    assert [a["action"] for a in access.audit_trail("ana")] == ["calibration", "calibration"]


def test_the_intensity_then_lives_between_the_two(conn: sqlite3.Connection) -> None:
    assert clamp_to_calibration(conn, "ana", 7.0) == 7.0  # never calibrated: unchanged
    access = ClinicianAccess(conn)
    p = SimulatedParticipant(threshold_ma=1.5, comfort_max_ma=4.0, seed=1)
    whole = calibrate(p, p, ceiling_ma=8.0)
    store_calibration(conn, "ana", whole, access)
    p3 = SimulatedParticipant(threshold_ma=2.5, comfort_max_ma=5.0, seed=1)
    dot3 = calibrate(p3, p3, ceiling_ma=8.0, electrode=3)
    store_calibration(conn, "ana", dot3, access)
    assert clamp_to_calibration(conn, "ana", 7.0) == whole.comfort_max_ma
    assert clamp_to_calibration(conn, "ana", 0.2) == whole.threshold_ma
    assert clamp_to_calibration(conn, "ana", 0.2, electrode=3) == dot3.threshold_ma
    assert clamp_to_calibration(conn, "ana", 3.0, electrode=5) == 3.0  # whole cell's range


def test_queued_answers_from_another_thread_drive_a_calibration() -> None:
    import threading

    from app.sessions.stimulator import QueuedAnswers

    glove = SimulatedParticipant(threshold_ma=1.0, comfort_max_ma=2.0, seed=4)
    spoken: list[str] = []
    answers = QueuedAnswers(spoken.append, timeout_s=5.0)
    done: list[object] = []

    def worker() -> None:  # as a TUI worker thread would run it
        done.append(calibrate(glove, answers, ceiling_ma=4.0, method="bisection"))

    t = threading.Thread(target=worker)
    t.start()
    # The "user" presses keys as the questions come: y when the current is at least 1 mA for
    # "felt it", n when it is above 2 mA for "comfortable".
    deadline = time.monotonic() + 20
    asked = 0
    while t.is_alive() and time.monotonic() < deadline:
        if len(spoken) > asked:
            asked = len(spoken)
            felt = "feel" in spoken[-1]
            level = glove.intensity_ma
            answers.put(("y" if level >= 1.0 else "n") if felt else ("n" if level > 2.0 else "y"))
        time.sleep(0.005)
    t.join(5)
    [result] = done
    assert result.threshold_ma == pytest.approx(1.0, abs=0.1)  # type: ignore[attr-defined]
    assert result.comfort_max_ma == pytest.approx(2.0, abs=0.1)  # type: ignore[attr-defined]


def test_queued_answers_time_out_to_stop() -> None:
    from app.sessions.stimulator import QueuedAnswers

    glove = SimulatedParticipant()
    with pytest.raises(CalibrationAborted):
        calibrate(glove, QueuedAnswers(timeout_s=0.05), ceiling_ma=5.0)
    assert glove.intensity_ma == 0.0 and glove.stops == 1
