"""The guided calibration from the Comfort screen: behind the PIN, on the glove, stored as the
clinician's change.

A simulated participant answers by key (or by the voice's yes/no) from the current the run asked
of the glove: it feels anything from THRESHOLD_MA and finds anything below COMFORT_MA
comfortable. What the user would notice is asserted: the questions spoken, the cells that reached
the glove, the current that flowed in the board simulator at each prompted level, and the rows in
the database.
"""

from __future__ import annotations

import json
import sqlite3
import statistics
import threading
import time
from pathlib import Path
from typing import Any

import pytest

from app.reading.backend import CALIBRATION_BUSY, ReadingMode, ReadingSettings
from app.reading.calibration import GuidedCalibration
from app.reading.clinician import StoredPin
from app.reading.presenter_backend import PresenterReadingBackend
from app.reading.store_profiles import StoreProfiles
from app.sessions.access import ClinicianAccess
from app.sessions.calibration import COMFORT_PROMPT, FELT_PROMPT, FULL_CELL
from app.sessions.schema import open_database
from app.tui.app import FingerEyeApp
from app.tui.screens.calibration import CalibrationPinScreen, CalibrationScreen, PromptLine
from app.tui.screens.comfort import ComfortScreen
from app.voice import commands as vc
from app.voice.control import act_on
from drivers.glove.events import CellPresented
from drivers.speech.base import RecordingSpeech
from profiles.model import Profile
from profiles.store import ProfileStore, Role
from tests.fakes.tui_fakes import PIN, Rig, make_rig, run_async, settle, until
from tests.functional.test_tui_real_backend import PULSE_S, Glove, page
from tests.unit.drivers.glove.trace_checks import last_activity_s, max_abs

SIZE = (100, 40)
THRESHOLD_MA = 1.5
COMFORT_MA = 3.2


def decide(text: str, level_ma: float) -> str:
    """The participant's key for the question asked about the stimulus at ``level_ma``."""
    if text == FELT_PROMPT:
        return "y" if level_ma >= THRESHOLD_MA else "n"
    assert text == COMFORT_PROMPT
    return "y" if level_ma < COMFORT_MA else "n"


async def open_calibration(app: FingerEyeApp, pilot: Any, pin: str = PIN) -> None:
    """F4, G, the PIN: the guided calibration screen."""
    await pilot.press("f4")
    await settle(app, pilot)
    assert isinstance(app.screen, ComfortScreen)
    await pilot.press("g")
    await settle(app, pilot)
    assert isinstance(app.screen, CalibrationPinScreen)
    await pilot.press(*pin, "enter")
    await settle(app, pilot)


async def choose_bisection_and_start(app: FingerEyeApp, pilot: Any) -> None:
    assert app.focused is not None and app.focused.id == "calibration-method"
    await pilot.press("right", "down", "down")  # Method: bisection; past Electrode to Start
    assert app.focused.id == "start-calibration"
    await pilot.press("space")


async def answer_until_done(
    app: FingerEyeApp, pilot: Any, via_voice: bool = False, stop_after: int | None = None
) -> list[tuple[str, float, str]]:
    """Answer every question as the participant; returns (question, level, key) per answer."""
    answered: list[tuple[str, float, str]] = []
    while app.calibration is not None:
        run = app.calibration
        await until(lambda r=run: r.waiting or app.calibration is not r, pilot, timeout_s=10)  # type: ignore[misc]
        if app.calibration is not run:
            break
        if stop_after is not None and len(answered) >= stop_after:
            return answered
        text = app.screen.query_one(PromptLine).text
        trial = run.trial_number
        key = decide(text, run.level_ma)
        answered.append((text, run.level_ma, key))
        if via_voice:
            assert act_on(app.backend, vc.Answer(key == "y"))
        else:
            await pilot.press(key)
        await until(lambda r=run, n=trial: r.trial_number > n or r.done.is_set(), pilot)  # type: ignore[misc]
    return answered


def in_memory(rig: Rig) -> Rig:
    rig.app.calibration_present_s = 0.01
    return rig


@run_async
async def test_keys_answer_the_spoken_questions_and_the_result_goes_into_the_profile() -> None:
    rig = in_memory(make_rig())
    async with rig.app.run_test(size=SIZE) as pilot:
        await until(lambda: rig.backend.state().loaded, pilot)
        await open_calibration(rig.app, pilot)
        assert isinstance(rig.app.screen, CalibrationScreen)
        assert "Guided calibration screen" in rig.spoken[-1]
        await choose_bisection_and_start(rig.app, pilot)
        answered = await answer_until_done(rig.app, pilot)
        await settle(rig.app, pilot)
    said = rig.spoken
    # Every question was spoken, both kinds, and both were answered both ways.
    assert said.count(FELT_PROMPT) + said.count(COMFORT_PROMPT) >= len(answered) - 1
    assert {(q, k) for q, _, k in answered} == {
        (FELT_PROMPT, "y"),
        (FELT_PROMPT, "n"),
        (COMFORT_PROMPT, "y"),
        (COMFORT_PROMPT, "n"),
    }
    ana = rig.profiles.get("Ana")
    assert ana.threshold_ma is not None and ana.comfort_max_ma is not None
    assert abs(ana.threshold_ma - THRESHOLD_MA) <= 0.1
    assert abs(ana.comfort_max_ma - COMFORT_MA) <= 0.1
    assert ana.threshold_ma <= ana.intensity_ma <= ana.comfort_max_ma
    result = said[-1]
    assert result.startswith(
        f"Calibration done: perception threshold {ana.threshold_ma:g} milliamps, comfort maximum "
        f"{ana.comfort_max_ma:g} milliamps"
    )
    assert f"Saved to profile Ana; its intensity is {ana.intensity_ma:g} milliamps" in result
    # One whole cell reached the (recorded) glove per question, and it was blank afterwards.
    shown = [s for s in rig.braille.shown if s.text == "calibration"]
    assert len(shown) == len(answered)
    assert all(s.cells == (FULL_CELL,) for s in shown)
    assert rig.braille.shown[-1].cells == ()
    # The reading limit is the new comfort maximum; reading works again.
    st = rig.backend.state()
    assert st.question == "" and st.limit_ma == ana.comfort_max_ma


@run_async
async def test_the_voice_yes_and_no_answer_it_too() -> None:
    rig = in_memory(make_rig())
    async with rig.app.run_test(size=SIZE) as pilot:
        await until(lambda: rig.backend.state().loaded, pilot)
        await open_calibration(rig.app, pilot)
        await choose_bisection_and_start(rig.app, pilot)
        answered = await answer_until_done(rig.app, pilot, via_voice=True)
        await settle(rig.app, pilot)
    assert len(answered) > 10
    assert rig.spoken[-1].startswith("Calibration done")
    assert rig.profiles.get("Ana").threshold_ma is not None
    # Outside a calibration nothing asks yes or no: the voice's answer does nothing.
    assert not act_on(rig.backend, vc.Answer(True))


@run_async
async def test_a_wrong_pin_opens_nothing() -> None:
    rig = in_memory(make_rig())
    async with rig.app.run_test(size=SIZE) as pilot:
        await until(lambda: rig.backend.state().loaded, pilot)
        await open_calibration(rig.app, pilot, pin="1111")
        assert isinstance(rig.app.screen, CalibrationPinScreen)
        assert rig.spoken[-1] == "wrong PIN, 2 tries left"
        await pilot.press("escape")
        await settle(rig.app, pilot)
        assert isinstance(rig.app.screen, ComfortScreen)  # back where it was asked from
    assert rig.app.calibration is None
    assert not any(s.text == "calibration" for s in rig.braille.shown)


@run_async
async def test_reading_keys_are_refused_while_it_runs_and_escape_cancels() -> None:
    rig = in_memory(make_rig())
    before = rig.profiles.get("Ana")
    async with rig.app.run_test(size=SIZE) as pilot:
        await until(lambda: rig.backend.state().loaded, pilot)
        await open_calibration(rig.app, pilot)
        await pilot.press("down", "down", "enter")  # Start, with the staircase
        await answer_until_done(rig.app, pilot, stop_after=3)
        await pilot.press("f6")
        await settle(rig.app, pilot)
        assert rig.spoken[-1].endswith("guided calibration running, trial 4")
        await pilot.press("p")  # reading would stimulate too: refused
        await settle(rig.app, pilot)
        assert f"limit: {CALIBRATION_BUSY}" in rig.spoken
        assert not rig.backend.state().playing
        await pilot.press("escape")
        await until(lambda: rig.app.calibration is None, pilot)
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "Guided calibration cancelled; nothing was stored."
        assert isinstance(rig.app.screen, CalibrationScreen)  # a second Escape goes back
        await pilot.press("escape")
        await settle(rig.app, pilot)
        assert isinstance(rig.app.screen, ComfortScreen)
    assert rig.profiles.get("Ana") == before
    assert rig.braille.shown[-1].cells == ()


# -- on the simulated glove, with the device's database ------------------------------------


def _db(tmp_path: Path) -> Path:
    db = tmp_path / "fingereye.sqlite3"
    conn = open_database(db)
    ClinicianAccess(conn).set_pin(PIN)
    conn.close()
    with ProfileStore.open(db) as store:
        store.create(
            Profile("Ana", intensity_ma=3.8, comfort_max_ma=4.0, max_intensity_ma=4.0),
            role=Role.CLINICIAN,
        )
    return db


class GloveRig:
    def __init__(self, tmp_path: Path) -> None:
        self.db = _db(tmp_path)
        self.glove = Glove()
        self.cells: list[CellPresented] = []
        self.glove.driver.add_listener(
            lambda e: self.cells.append(e) if isinstance(e, CellPresented) else None
        )
        self.speech = RecordingSpeech()
        self.profiles = StoreProfiles(self.db)
        settings = ReadingSettings(ReadingMode.BRAILLE, 120, 3.8, 4.0, "Ana", ceiling_ma=4.0)
        self.backend = PresenterReadingBackend(
            page, self.glove.braille, self.speech, driver=self.glove.driver, settings=settings
        )
        self.app = FingerEyeApp(
            self.backend, self.profiles, StoredPin(self.db), self.speech, profile_name="Ana"
        )
        self.app.calibration_present_s = 0.3  # long enough to see the plateau on the trace

    def close(self) -> None:
        self.backend.close()
        self.glove.braille.close()
        self.profiles.close()

    def plateau_ma(self, event: CellPresented) -> float:
        """The median plateau current the board gave while that stimulus lasted (ramp done)."""
        t0 = event.t_s + 0.12
        t1 = event.t_s + (event.duration_s or 0.3)
        amps = [abs(r.wave.sense_a) * 1000 for r in self.glove.sim.pulse_records(t0, t1)]
        return statistics.median(amps) if amps else 0.0

    def rows(self, sql: str) -> list[tuple[Any, ...]]:
        conn = sqlite3.connect(self.db)
        try:
            return [tuple(r) for r in conn.execute(sql)]
        finally:
            conn.close()


@pytest.fixture
def glove_rig(tmp_path: Path) -> Any:
    rig = GloveRig(tmp_path)
    yield rig
    rig.close()


@run_async
async def test_on_the_glove_each_prompted_level_flowed_and_the_result_is_audited(
    glove_rig: GloveRig,
) -> None:
    rig = glove_rig
    async with rig.app.run_test(size=SIZE) as pilot:
        await until(lambda: rig.backend.state().loaded, pilot)
        await open_calibration(rig.app, pilot)
        await choose_bisection_and_start(rig.app, pilot)
        answered = await answer_until_done(rig.app, pilot)
        ended = time.monotonic()
        await settle(rig.app, pilot)
        said = rig.speech.texts
    # The result is the last thing the run says. (Once, in a full test run on the loaded 2-core
    # build machine, the glove's 100 ms watchdog tripped after it — the heartbeat thread was
    # starved by the load — and the app rightly said so; that is the driver's safe stop, not
    # the calibration's concern.)
    done = [i for i, text in enumerate(said) if text.startswith("Calibration done")]
    assert done, said[-3:]
    assert all("watchdog" in text for text in said[done[0] + 1 :]), said[-3:]
    # The calibration, every trial, in the session log, audited as the clinician's.
    ((user, electrode, method, threshold_ma, comfort_ma, trials_json),) = rig.rows(
        "SELECT user, electrode, method, threshold_ma, comfort_max_ma, trials_json"
        " FROM calibrations"
    )
    assert (user, electrode, method) == ("Ana", None, "bisection")
    trials = json.loads(trials_json)
    assert [t["intensity_ma"] for t in trials] == pytest.approx([a[1] for a in answered], abs=1e-3)
    assert abs(threshold_ma - THRESHOLD_MA) <= 0.1 and abs(comfort_ma - COMFORT_MA) <= 0.1
    audit = ClinicianAccess(open_database(rig.db)).audit_trail("Ana")
    assert [a["action"] for a in audit] == ["calibration"]
    # Each question came after its stimulus: the whole cell at the level asked, on the skin.
    stimuli = [e for e in rig.cells if e.cell == FULL_CELL]
    assert len(stimuli) == len(trials)
    # The first at 0.2 mA although reading had the glove at 3.8 mA: the ramp down is waited for.
    for event, trial in zip(stimuli, trials, strict=True):
        assert rig.plateau_ma(event) == pytest.approx(trial["intensity_ma"], abs=0.05)
    peak_ma, _ = max_abs(rig.glove.sim, stimuli[0].t_s, ended)
    assert peak_ma <= 4.0 + 0.05  # never above the clinician ceiling
    assert last_activity_s(rig.glove.sim, ended + 0.05, time.monotonic()) is None
    # Into the profile as a clinician change; the intensity clamped under the comfort maximum.
    with ProfileStore.open(rig.db) as store:
        ana = store.get("Ana")
        changes = {c.setting: c for c in store.history("Ana") if c.action == "set"}
    assert ana.perception_threshold_ma == round(threshold_ma, 3)
    assert ana.comfort_max_ma == round(comfort_ma, 3)
    assert ana.intensity_ma == ana.comfort_max_ma  # was 3.8, above the new maximum
    assert changes["intensity_ma"].old_value == 3.8
    assert all(c.role == "clinician" for c in changes.values())
    assert rig.backend.state().limit_ma == ana.comfort_max_ma


@run_async
async def test_the_emergency_stop_ends_it_at_once_and_nothing_is_stored(
    glove_rig: GloveRig,
) -> None:
    rig = glove_rig
    with ProfileStore.open(rig.db) as store:
        before = store.get("Ana")
    async with rig.app.run_test(size=SIZE) as pilot:
        await until(lambda: rig.backend.state().loaded, pilot)
        await open_calibration(rig.app, pilot)
        await choose_bisection_and_start(rig.app, pilot)
        await answer_until_done(rig.app, pilot, stop_after=6)
        await pilot.press("y")  # the 7th stimulus is 2.2 mA: stop while it flows
        await until(lambda: bool(rig.cells) and rig.glove.plateau_ma(0.05) > 1.0, pilot)
        await pilot.press("ctrl+x")
        pressed = time.monotonic()
        await until(lambda: rig.app.calibration is None, pilot)
        await settle(rig.app, pilot)
        await pilot.pause(0.3)
        assert last_activity_s(rig.glove.sim, pressed + PULSE_S, time.monotonic()) is None
        said = rig.speech.texts
        assert said[-1] == "Guided calibration stopped by the emergency stop; nothing was stored."
        assert not rig.backend.state().stimulation_on
    assert rig.rows("SELECT COUNT(*) FROM calibrations") == [(0,)]
    with ProfileStore.open(rig.db) as store:
        assert store.get("Ana") == before


def test_a_stop_given_during_a_stimulus_still_ends_the_run() -> None:
    """Escape pressed while the glove stimulates (no question waiting) is not lost."""
    rig = make_rig()
    run = GuidedCalibration(rig.backend, rig.profiles.get("Ana"), present_s=0.01)
    run.cancel()
    outcome = run.run()
    assert outcome.result is None and outcome.stopped_by == "cancel"
    assert outcome.message == "Guided calibration cancelled; nothing was stored."
    assert rig.backend.state().question == ""


@pytest.mark.parametrize("delay_s", [0.0, 0.05, 0.15, 0.25])
def test_a_cancel_from_another_thread_is_never_lost(delay_s: float) -> None:
    """Whenever it comes (during a stimulus, while stale answers are dropped, while waiting),
    a cancel ends the run at once, not after the two minutes an unanswered question waits."""
    rig = make_rig()
    run = GuidedCalibration(rig.backend, rig.profiles.get("Ana"), present_s=0.1, timeout_s=30)
    threading.Timer(delay_s, run.cancel).start()
    started = time.monotonic()
    outcome = run.run()
    assert time.monotonic() - started < 2.0
    assert outcome.result is None and outcome.stopped_by == "cancel"
    assert rig.braille.shown[-1].cells == ()  # the cell is off


@run_async
async def test_the_screen_answers_keys_while_the_glove_stimulates() -> None:
    """The run is a worker: during a 1 s stimulus, Tab moves focus and is said at once."""
    rig = make_rig()
    rig.app.calibration_present_s = 1.0
    async with rig.app.run_test(size=SIZE) as pilot:
        await until(lambda: rig.backend.state().loaded, pilot)
        await open_calibration(rig.app, pilot)
        await pilot.press("down", "down", "enter")
        await until(lambda: any(s.text == "calibration" for s in rig.braille.shown), pilot)
        shown_at = time.monotonic()
        await pilot.press("tab")
        await until(lambda: rig.spoken[-1].startswith("Running: feel the glove"), pilot)
        answered_s = time.monotonic() - shown_at
        still_stimulating = rig.braille.shown[-1].text == "calibration"
        await pilot.press("escape")
        await until(lambda: rig.app.calibration is None, pilot)
    assert answered_s < 0.5 and still_stimulating


@run_async
async def test_one_dot_alone_is_kept_in_the_log_and_leaves_the_profile(tmp_path: Path) -> None:
    rig = in_memory(make_rig())
    db = tmp_path / "fingereye.sqlite3"
    conn = open_database(db)
    ClinicianAccess(conn).set_pin(PIN)
    conn.close()
    rig.app.pin_check = StoredPin(db)
    before = rig.profiles.get("Ana")
    async with rig.app.run_test(size=SIZE) as pilot:
        await until(lambda: rig.backend.state().loaded, pilot)
        await open_calibration(rig.app, pilot)
        await pilot.press("right", "down")  # bisection; then Electrode
        await pilot.press("right", "right", "right")  # whole cell -> dot 1 -> dot 2 -> dot 3
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "electrode dot 3 alone, kept in the session log"
        await pilot.press("down", "space")
        answered = await answer_until_done(rig.app, pilot)
        await settle(rig.app, pilot)
    assert rig.spoken[-1].startswith("Calibration of dot 3 done: perception threshold")
    assert rig.spoken[-1].endswith(
        "Kept for dot 3 in the session log; the profile keeps the whole cell's limits."
    )
    shown = [s.cells for s in rig.braille.shown if s.text == "calibration"]
    assert len(shown) == len(answered) and set(shown) == {(0b100,)}  # dot 3 only
    assert rig.profiles.get("Ana") == before
    conn = sqlite3.connect(db)
    ((user, electrode, threshold_ma),) = conn.execute(
        "SELECT user, electrode, threshold_ma FROM calibrations"
    ).fetchall()
    conn.close()
    assert (user, electrode) == ("Ana", 3) and abs(threshold_ma - THRESHOLD_MA) <= 0.1
