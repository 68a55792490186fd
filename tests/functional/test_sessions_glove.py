"""`fingereye sessions calibrate|recognition` on the (simulated) glove, run in-process.

The board simulator runs on a manual clock so the run takes simulated time only; the participant
types answers on stdin, deciding from the current the glove was asked to give. What flowed is
checked on the simulator's electrode trace.
"""

from __future__ import annotations

import json
import re
import sqlite3
from collections.abc import Iterator
from pathlib import Path

import pytest

from app import cli, paths
from app.commands import sessions_trials as cli_trials
from app.sessions.access import ClinicianAccess
from app.sessions.glove_stimulator import GloveStimulator, calibration_settings
from app.sessions.recognition import CELL_LETTERS
from app.sessions.schema import open_database
from drivers.braille_out.glove import GloveBraille
from drivers.glove import GloveDriver, GloveSimulator, ManualClock
from drivers.glove.events import CellPresented
from profiles.model import Profile
from profiles.store import ProfileStore
from tests.unit.drivers.glove.trace_checks import last_activity_s, max_abs

PIN = "739146"
THRESHOLD_MA = 1.5
COMFORT_MA = 3.2


class Participant:
    """Reads the spoken question and answers on stdin from what the glove was set to."""

    def __init__(self) -> None:
        self.glove: GloveStimulator | None = None
        self.sim: GloveSimulator | None = None
        self.question = ""
        self.lines = [PIN]
        self.answers = 0
        self.stop_after: int | None = None
        self.comfort_ma = COMFORT_MA
        self.cells: list[int] = []  # presented on the glove since the last question

    def readline(self) -> str:
        if self.lines:
            return self.lines.pop(0) + "\n"
        assert self.glove is not None
        self.answers += 1
        if self.stop_after is not None and self.answers > self.stop_after:
            return ""  # the end of input
        ma = self.glove.driver.target_ma
        if "feel" in self.question.lower():
            return ("y" if ma >= THRESHOLD_MA else "n") + "\n"
        if "comfortable" in self.question.lower():
            return ("yes" if ma < self.comfort_ma else "no") + "\n"
        # A recognition trial: read back every cell felt, right.
        felt, self.cells = self.cells, []
        return "".join(CELL_LETTERS.get(c, "?") for c in felt) + "\n"


@pytest.fixture
def home(tmp_path: Path) -> Path:
    paths.set_home(tmp_path)
    conn = open_database(paths.database_path())
    ClinicianAccess(conn).set_pin(PIN)
    conn.close()
    return tmp_path


@pytest.fixture
def participant(monkeypatch: pytest.MonkeyPatch) -> Iterator[Participant]:
    p = Participant()

    def open_glove(
        ceiling_ma: float,
        bus_number: int | None = None,
        phase_width_us: int | None = None,
        pulse_rate_hz: float | None = None,
        **_service: object,  # the glove service's address and user: here the driver in-process
    ) -> GloveStimulator:
        assert bus_number is None
        clock = ManualClock()
        p.cells = []
        p.sim = GloveSimulator(clock, sweat_drop=0.0)
        driver = GloveDriver(
            p.sim,
            calibration_settings(ceiling_ma, phase_width_us, pulse_rate_hz),
            clock=clock,
            background=False,
        )
        driver.add_listener(
            lambda e: p.cells.append(e.cell) if isinstance(e, CellPresented) else None
        )
        p.glove = GloveStimulator(GloveBraille(driver.open(), bus=p.sim))
        return p.glove

    def ask(text: str) -> None:
        p.question = text

    monkeypatch.setattr(GloveStimulator, "open", staticmethod(open_glove))
    monkeypatch.setattr(cli_trials, "prompt", ask)
    monkeypatch.setattr("sys.stdin", p)
    yield p


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, dict]:  # type: ignore[type-arg]
    code = cli.main(["sessions", *args, "--pin-stdin", "--json"])
    out, err = capsys.readouterr()
    return code, json.loads(out) if code == 0 else {"stderr": err}


def test_calibration_on_the_glove_converges_stores_and_stays_under_the_ceiling(
    home: Path, participant: Participant, capsys: pytest.CaptureFixture[str]
) -> None:
    with ProfileStore.open(paths.database_path()) as profiles:
        profiles.create(
            Profile(name="ana", intensity_ma=3.6, comfort_max_ma=3.8, phase_width_us=300)
        )
    ceiling_ma = 3.8  # the profile's maximum intensity is 4 mA: the flag's ceiling is lower
    code, doc = run(capsys, "calibrate", "--user", "ana", "--ceiling-ma", str(ceiling_ma))
    assert code == 0
    assert doc["converged"] and doc["calibration_id"] is not None and not doc["simulated"]
    assert abs(doc["perception_threshold_ma"] - THRESHOLD_MA) <= 0.15
    assert abs(doc["comfort_max_ma"] - COMFORT_MA) <= 0.15

    sim = participant.sim
    assert sim is not None
    assert sim.phase_width_us == 300  # calibrated with the waveform ana reads with
    end_s = sim.now_s()
    peak_ma, _ = max_abs(sim, 0.0, end_s)
    assert 0.5 * COMFORT_MA < peak_ma <= ceiling_ma + 0.05  # it stimulated, never above the ceiling
    last = last_activity_s(sim, 0.0, end_s)
    assert last is not None and last < end_s  # nothing flows after the run: the glove is at zero
    assert participant.glove is not None and participant.glove.driver.target_ma == 0.0

    conn = sqlite3.connect(paths.database_path())
    row = conn.execute("SELECT user, electrode, threshold_ma, comfort_max_ma FROM calibrations")
    user, electrode, threshold_ma, comfort_ma = row.fetchone()
    assert (user, electrode) == ("ana", None)
    assert threshold_ma == pytest.approx(doc["perception_threshold_ma"], abs=1e-3)
    # Into the profile as a clinician's change; the intensity now lives between the two.
    with ProfileStore.open(paths.database_path()) as profiles:
        ana = profiles.get("ana")
        changes = {c.setting: c for c in profiles.history("ana") if c.action == "set"}
    assert changes, profiles
    assert ana.perception_threshold_ma == doc["perception_threshold_ma"]
    assert ana.comfort_max_ma == doc["comfort_max_ma"]
    assert ana.intensity_ma == pytest.approx(comfort_ma, abs=1e-3)  # was 3.6, above it
    assert doc["profile"]["intensity_ma"] == ana.intensity_ma
    assert {"perception_threshold_ma", "comfort_max_ma", "intensity_ma"} <= set(changes)
    assert all(c.role == "clinician" for c in changes.values())
    assert changes["intensity_ma"].old_value == 3.6


def test_a_calibration_ceiling_is_capped_by_the_profile_maximum(
    home: Path, participant: Participant, capsys: pytest.CaptureFixture[str]
) -> None:
    with ProfileStore.open(paths.database_path()) as profiles:
        profiles.create(Profile(name="bo", intensity_ma=1.2, perception_threshold_ma=0.5))
    # This participant finds everything comfortable: only the ceiling stops the climb.
    participant.comfort_ma = 99.0
    code, doc = run(capsys, "calibrate", "--user", "bo", "--ceiling-ma", "8", "--method",
                    "bisection")  # fmt: skip
    assert code == 0
    assert doc["ceiling_ma"] == 4.0  # bo's maximum intensity
    assert participant.sim is not None
    peak_ma, _ = max_abs(participant.sim, 0.0, participant.sim.now_s())
    assert peak_ma <= 4.0 + 0.05
    with ProfileStore.open(paths.database_path()) as profiles:
        bo = profiles.get("bo")
    assert bo.perception_threshold_ma <= bo.intensity_ma <= bo.comfort_max_ma
    assert bo.intensity_ma == pytest.approx(doc["perception_threshold_ma"], abs=1e-3)


def test_the_end_of_input_stops_a_run_and_the_glove(
    home: Path, participant: Participant, capsys: pytest.CaptureFixture[str]
) -> None:
    participant.stop_after = 3
    code, doc = run(capsys, "calibrate", "--user", "cy", "--ceiling-ma", "5")
    assert code != 0 and doc["stderr"] == "fingereye: calibration stopped\n"
    assert participant.glove is not None and participant.glove.driver.target_ma == 0.0
    conn = sqlite3.connect(paths.database_path())
    assert conn.execute("SELECT COUNT(*) FROM calibrations").fetchone() == (0,)


def test_recognition_on_the_glove_at_the_calibrated_current(
    home: Path, participant: Participant, capsys: pytest.CaptureFixture[str]
) -> None:
    code, cal = run(capsys, "calibrate", "--user", "di", "--ceiling-ma", "5")
    assert code == 0 and cal["profile"] is None  # no profile: only the calibration is kept
    participant.lines = [PIN]
    code, test = run(capsys, "recognition", "--user", "di", "--count", "4")
    assert code == 0 and test["trials"] == 4 and test["test_id"] is not None
    assert test["accuracy"] == 1.0  # every letter reached the glove and was read back
    assert participant.sim is not None
    mid_ma = (cal["perception_threshold_ma"] + cal["comfort_max_ma"]) / 2
    peak_ma, _ = max_abs(participant.sim, 0.0, participant.sim.now_s())
    assert 0.8 * mid_ma < peak_ma <= mid_ma + 0.05  # the test's current is also its ceiling
    conn = sqlite3.connect(paths.database_path())
    assert conn.execute("SELECT COUNT(*) FROM recognition_tests").fetchone() == (1,)


def test_the_plain_output_says_the_limits_and_the_profile_change(
    home: Path, participant: Participant, capsys: pytest.CaptureFixture[str]
) -> None:
    with ProfileStore.open(paths.database_path()) as profiles:
        profiles.create(Profile(name="eve", intensity_ma=1.2, perception_threshold_ma=0.5))
    code = cli.main(["sessions", "calibrate", "--user", "eve", "--ceiling-ma", "5", "--pin-stdin"])
    out = capsys.readouterr().out.splitlines()
    assert code == 0 and len(out) == 2
    said = re.fullmatch(
        r"eve, whole cell: threshold ([\d.]+) mA, comfort max ([\d.]+) mA"
        r" \((\d+) trials, staircase\)",
        out[0],
    )
    assert said is not None, out[0]
    assert abs(float(said[1]) - THRESHOLD_MA) <= 0.15 and abs(float(said[2]) - COMFORT_MA) <= 0.15
    # Eve's 1.2 mA was below her new threshold: her intensity is raised to it.
    assert out[1] == f"Profile eve updated; its intensity is now {said[1]} mA (was 1.2)."
