"""The TUI's real backend: the presenter on the simulated glove, judged by what flowed.

Every assertion on stimulation reads the simulator's own record of the pulses it delivered (the
electrode trace), not the driver's idea of it; every assertion on the log reads the database.
"""

from __future__ import annotations

import statistics
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from app.braille import BrailleTranslator
from app.demo import DemoWord
from app.reading.backend import (
    EventKind,
    ReadingBackend,
    ReadingEvent,
    ReadingMode,
    ReadingSettings,
)
from app.reading.clinician import NO_PIN_MESSAGE, StoredPin
from app.reading.live_session import SessionConfig
from app.reading.presenter_backend import PresenterReadingBackend
from app.reading.profiles import InMemoryProfiles, TuiProfile
from app.sessions.access import ClinicianAccess
from app.sessions.schema import open_database
from app.tui.app import FingerEyeApp
from drivers.braille_out.glove import GloveBraille
from drivers.glove import GloveDriver, GloveSimulator
from drivers.speech.base import RecordingSpeech
from tests.fakes.tui_fakes import run_async, settle, until
from tests.unit.drivers.glove.trace_checks import last_activity_s

PULSE_S = 280e-6  # one electrode's biphasic pulse at the default 100 us phase width
TEXT = (
    "the quick brown fox jumps over a lazy dog and then reads some more words on the glove "
    "until the end of this rather long line of text comes at last for everyone"
)


def page() -> list[DemoWord]:
    words = BrailleTranslator().translate(TEXT).words
    return [DemoWord(w.text, w.cells, i // 6) for i, w in enumerate(words)]


class FakeClock:
    def __init__(self) -> None:
        self.t = 1000.0

    def __call__(self) -> float:
        return self.t


@dataclass
class Glove:
    sim: GloveSimulator = field(default_factory=GloveSimulator)
    driver: GloveDriver = field(init=False)
    braille: GloveBraille = field(init=False)

    def __post_init__(self) -> None:
        self.driver = GloveDriver(self.sim).open()
        self.braille = GloveBraille(self.driver, bus=self.sim)

    def plateau_ma(self, window_s: float = 0.5) -> float:
        """The median plateau current of the pulses the board delivered in the last window."""
        now = time.monotonic()
        amps = [abs(r.wave.sense_a) * 1000 for r in self.sim.pulse_records(now - window_s, now)]
        return statistics.median(amps) if amps else 0.0


class Rig:
    def __init__(self, tmp_path: Path, settings: ReadingSettings, **session: object) -> None:
        self.glove = Glove()
        self.speech = RecordingSpeech()
        self.db = tmp_path / "fingereye.sqlite"
        self.clock = FakeClock()
        config = SessionConfig(self.db, clock=self.clock, limit_ramp_s=0.3, **session)  # type: ignore[arg-type]
        self.backend = PresenterReadingBackend(
            page,
            self.glove.braille,
            self.speech,
            driver=self.glove.driver,
            settings=settings,
            session=config,
            glove_name="simulated",
        )
        self.events: list[ReadingEvent] = []
        self.backend.subscribe(self.events.append)
        self.stop = threading.Event()
        self.backend.load()
        self.thread = threading.Thread(target=self.backend.run, args=(self.stop,), daemon=True)
        self.thread.start()

    def wait_for(self, predicate, timeout_s: float = 5.0) -> None:  # type: ignore[no-untyped-def]
        deadline = time.monotonic() + timeout_s
        while not predicate():
            assert time.monotonic() < deadline, "condition not reached in time"
            time.sleep(0.01)

    def words_presented(self) -> list[str]:
        return [e.detail for e in self.events if e.kind is EventKind.WORD]

    def close(self) -> None:
        self.stop.set()
        self.thread.join(5.0)
        self.backend.close()
        self.glove.braille.close()

    def rows(self, sql: str) -> list[tuple[object, ...]]:
        conn = open_database(self.db)
        try:
            return [tuple(r) for r in conn.execute(sql)]
        finally:
            conn.close()


SETTINGS = ReadingSettings(ReadingMode.BRAILLE, 120, 1.0, 3.0, "ana", ceiling_ma=3.0)


@pytest.fixture
def rig(tmp_path: Path) -> Iterator[Rig]:
    r = Rig(tmp_path, SETTINGS)
    yield r
    r.close()


def test_it_is_a_reading_backend(rig: Rig) -> None:
    assert isinstance(rig.backend, ReadingBackend)


def test_emergency_stop_zeroes_the_electrodes_within_one_pulse(rig: Rig) -> None:
    rig.backend.start()
    rig.wait_for(lambda: len(rig.words_presented()) >= 2)
    now = time.monotonic()
    assert last_activity_s(rig.glove.sim, now - 0.3, now) is not None  # it was stimulating
    rig.backend.emergency_stop()
    returned = time.monotonic()
    time.sleep(0.3)
    assert last_activity_s(rig.glove.sim, returned + PULSE_S, time.monotonic()) is None
    st = rig.backend.state()
    assert not st.stimulation_on and not st.playing and st.tracking.value == "stopped"
    # Navigation does not bring it back: only an explicit start re-arms.
    rig.backend.next()
    time.sleep(0.3)
    assert last_activity_s(rig.glove.sim, returned + PULSE_S, time.monotonic()) is None
    assert rig.events[-1].kind is EventKind.LIMIT
    rig.backend.start()
    rig.wait_for(lambda: rig.glove.plateau_ma(0.2) > 0.5)
    assert rig.backend.state().stimulation_on


def test_intensity_keys_change_the_current_that_flows_up_to_the_ceiling(rig: Rig) -> None:
    rig.backend.start()
    rig.wait_for(lambda: len(rig.words_presented()) >= 3)
    before = rig.glove.plateau_ma()
    assert 0.8 <= before <= 1.05
    for _ in range(6):  # 1 mA + 6 x 0.5 mA asks for 4 mA: the ceiling is 3
        rig.backend.stronger()
    assert rig.backend.state().intensity_ma == 3.0
    assert any(e.kind is EventKind.LIMIT and "ceiling" in e.detail for e in rig.events)
    time.sleep(1.2)  # the driver ramps at 4 mA/s
    after = rig.glove.plateau_ma()
    assert 2.6 <= after <= 3.0 + 1e-6
    now = time.monotonic()
    peak = max(abs(r.wave.current_a).max() * 1000 for r in rig.glove.sim.pulse_records(0, now))
    assert peak <= 3.0 + 1e-6  # never above the ceiling, not even on an edge
    rig.backend.weaker()
    rig.backend.weaker()
    time.sleep(0.8)
    assert 1.7 <= rig.glove.plateau_ma() <= 2.05


def test_a_reading_session_lands_in_the_log_with_its_stop(rig: Rig) -> None:
    rig.backend.start()
    rig.wait_for(lambda: len(rig.words_presented()) >= 3)
    rig.backend.emergency_stop()
    time.sleep(0.2)
    rig.close()
    (session,) = rig.rows("SELECT id, user, mode, end_reason FROM sessions")
    assert session[1:] == ("ana", "braille", "ended")
    logged = [r[0] for r in rig.rows("SELECT word FROM words ORDER BY t_unix_s")]
    assert logged[:3] == ["the", "quick", "brown"]
    kinds = [r[0] for r in rig.rows("SELECT kind FROM session_events")]
    assert "emergency_stop" in kinds


def test_the_session_limit_ramps_down_stops_and_is_announced(tmp_path: Path) -> None:
    settings = ReadingSettings(
        ReadingMode.BRAILLE, 120, 2.0, 3.0, "ana", ceiling_ma=3.0, max_session_minutes=1
    )
    rig = Rig(tmp_path, settings)
    try:
        rig.backend.start()
        rig.wait_for(lambda: rig.glove.plateau_ma(0.3) > 1.5)
        # A 1-minute session is inside the 5- and 1-minute warnings from its start: one warning.
        rig.wait_for(lambda: any(e.detail.startswith("reading time:") for e in rig.events))
        said = [u.text for u in rig.speech.utterances]
        assert "Reading time: 1 minute left this session." in said
        rig.clock.t += 61.0
        rig.wait_for(lambda: not rig.backend.state().stimulation_on, timeout_s=5.0)
        stopped = time.monotonic()
        time.sleep(0.3)
        assert last_activity_s(rig.glove.sim, stopped + PULSE_S, time.monotonic()) is None
        said = [u.text for u in rig.speech.utterances]
        assert "Session time limit reached. Stimulation is stopping now." in said
        assert any(e.kind is EventKind.LIMIT and "limit reached" in e.detail for e in rig.events)
        rig.backend.start()  # refused: the limit holds
        time.sleep(0.3)
        assert last_activity_s(rig.glove.sim, stopped + PULSE_S, time.monotonic()) is None
    finally:
        rig.close()
    codes = [r[0] for r in rig.rows("SELECT kind FROM session_events")]
    assert "limit_reached" in codes


def test_the_comfort_question_is_asked_and_the_answer_logged(tmp_path: Path) -> None:
    rig = Rig(tmp_path, SETTINGS, comfort_interval_s=120.0)
    try:
        rig.backend.start()
        rig.wait_for(lambda: len(rig.words_presented()) >= 1)
        assert not rig.backend.answer_comfort("4")  # nothing asked yet
        rig.clock.t += 121.0
        rig.wait_for(lambda: rig.backend.state().question == "comfort")
        assert any("How comfortable" in u.text for u in rig.speech.utterances)
        assert rig.backend.answer_comfort("4")
        assert rig.backend.state().question == ""
    finally:
        rig.close()
    assert rig.rows("SELECT rating, via FROM comfort_ratings") == [(4, "key")]


def test_stored_pin_tells_how_to_set_one_then_checks_the_hash(tmp_path: Path) -> None:
    db = tmp_path / "fingereye.sqlite"
    check = StoredPin(db)
    assert check.setup_message() == NO_PIN_MESSAGE
    result = check.verify("1234")
    assert not result.ok and "fingereye sessions pin" in result.message
    conn = open_database(db)
    ClinicianAccess(conn).set_pin("246801")
    conn.close()
    assert check.setup_message() is None
    assert check.verify("1111").message == "wrong PIN, 2 tries left"
    assert check.verify("246801").ok
    assert not check.verify("1111").ok
    assert not check.verify("2222").ok
    locked = check.verify("3333")
    assert not locked.ok and locked.message.startswith("locked")
    assert not check.verify("246801").ok  # even the right PIN waits out the lockout


SIZE = (100, 40)


@run_async
async def test_tui_keys_on_the_simulated_glove(tmp_path: Path) -> None:
    """Keys in the real app: + raises the current that flows, Control X zeroes it, the session
    is logged, and the Clinician screen says how to set a PIN."""
    glove = Glove()
    speech = RecordingSpeech()
    db = tmp_path / "fingereye.sqlite"
    profiles = InMemoryProfiles(
        [TuiProfile("Ana", reading_speed_wpm=120, intensity_ma=1.0, max_intensity_ma=2.0)]
    )
    backend = PresenterReadingBackend(
        page,
        glove.braille,
        speech,
        driver=glove.driver,
        session=SessionConfig(db),
        glove_name="simulated",
    )
    app = FingerEyeApp(backend, profiles, StoredPin(db), speech, profile_name="Ana")
    try:
        async with app.run_test(size=SIZE) as pilot:
            await until(lambda: backend.state().loaded, pilot)
            await settle(app, pilot)
            await pilot.press("p")
            await until(lambda: glove.plateau_ma(0.3) > 0.8, pilot)
            assert glove.plateau_ma() <= 1.05
            for _ in range(4):
                await pilot.press("plus")
            await until(lambda: glove.plateau_ma(0.3) > 1.8, pilot)
            assert backend.state().intensity_ma == 2.0  # the 2 mA ceiling held
            await settle(app, pilot)
            assert "limit: ceiling 2 milliamps" in [u.text for u in speech.utterances]
            await pilot.press("ctrl+x")
            pressed = time.monotonic()
            await until(lambda: not backend.state().stimulation_on, pilot)
            await pilot.pause(0.3)
            assert last_activity_s(glove.sim, pressed + PULSE_S, time.monotonic()) is None
            await pilot.press("f5")
            await settle(app, pilot)
            assert any(NO_PIN_MESSAGE in u.text for u in speech.utterances)
            await pilot.press("ctrl+q")
    finally:
        backend.close()
        glove.braille.close()
    conn = open_database(db)
    try:
        sessions = conn.execute("SELECT user, end_reason FROM sessions").fetchall()
        words = conn.execute("SELECT count(*) FROM words").fetchone()[0]
        kinds = [r[0] for r in conn.execute("SELECT kind FROM session_events")]
    finally:
        conn.close()
    assert [tuple(s) for s in sessions] == [("Ana", "ended")]
    assert words >= 1
    assert "emergency_stop" in kinds


def test_a_profile_sets_the_gloves_ceiling_phase_width_and_pulse_rate(rig: Rig) -> None:
    rig.backend.start()
    rig.wait_for(lambda: rig.glove.plateau_ma(0.3) > 0.8)
    rig.backend.apply(
        ReadingSettings(
            ReadingMode.BRAILLE,
            120,
            2.0,
            1.5,
            "ben",
            ceiling_ma=2.0,
            phase_width_us=200,
            pulse_rate_hz=50.0,
        )
    )
    st = rig.backend.state()
    assert (st.profile, st.intensity_ma, st.limit_ma) == ("ben", 1.5, 1.5)  # comfort max holds
    s = rig.glove.driver.settings
    assert (s.phase_width_us, s.pulse_rate_hz, s.clinician_ceiling_ma) == (200, 50, 2.0)
    time.sleep(1.0)
    now = time.monotonic()
    records = rig.glove.sim.pulse_records(now - 0.6, now)
    assert records and rig.glove.driver.fault is None
    # 200 us phases as set: each pulse is 2 x 200 us + gap and tail long
    assert min(r.wave.duration_us for r in records) >= 400
    assert 1.2 <= rig.glove.plateau_ma() <= 1.5 + 1e-6
    rig.backend.set_intensity(9.0)
    assert rig.backend.state().intensity_ma == 1.5


def test_a_glove_fault_stops_reading_is_said_and_logged_and_p_tries_again(rig: Rig) -> None:
    rig.backend.start()
    rig.wait_for(lambda: len(rig.words_presented()) >= 2)
    rig.glove.sim.inject("short", time.monotonic())  # every electrode: skin contact lost
    rig.wait_for(lambda: not rig.backend.state().stimulation_on)
    faulted = time.monotonic()
    st = rig.backend.state()
    assert not st.playing and st.message.startswith("glove fault")
    error = next(e for e in rig.events if e.kind is EventKind.ERROR)
    assert "stimulation off. Press P to try again" in error.detail
    time.sleep(0.3)
    assert last_activity_s(rig.glove.sim, faulted + PULSE_S, time.monotonic()) is None
    rig.glove.sim.inject("recover", time.monotonic())
    rig.backend.start()  # the explicit re-arm
    rig.wait_for(lambda: rig.glove.plateau_ma(0.2) > 0.5)
    rig.close()
    assert "fault" in [r[0] for r in rig.rows("SELECT kind FROM session_events")]
