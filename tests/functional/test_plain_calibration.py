"""The plain mode's clinician commands through a pseudo-terminal: the guided calibration on the
(simulated) glove, and the Clinician screen's chart summaries line by line, both behind the PIN."""

from __future__ import annotations

import json
import sqlite3
import time
from pathlib import Path

import pexpect

from app.reading.session_charts import charts_for
from app.sessions import events as ev
from app.sessions.access import ClinicianAccess
from app.sessions.schema import open_database
from app.sessions.store import SessionStore, Viewer
from app.sessions.writer import SessionLog
from profiles.store import ProfileStore
from tests.functional.test_plain import PIN, send, spawn, spoken

THRESHOLD_MA = 1.5
COMFORT_MA = 3.2
QUESTION = (
    r"trial (\d+), ([\d.]+) mA: (Did you feel it\? Yes or no\.|Is it comfortable\? Yes or no\.)"
)
DONE = r"Calibration done: [^\r\n]*"
OVER = r"Guided calibration [^\r\n]*nothing was stored\."


def db_path(home: Path) -> Path:
    return home / "data" / "fingereye.sqlite3"


def participant(child: pexpect.spawn, stop_after: int | None = None) -> list[tuple[float, str]]:
    """Answer each printed question from the current it names; returns (level, answer)."""
    answered: list[tuple[float, str]] = []
    while True:
        i = child.expect([QUESTION, DONE, OVER], timeout=20)
        if i:
            return answered
        if stop_after is not None and len(answered) >= stop_after:
            return answered
        level_ma, question = float(child.match.group(2)), child.match.group(3)
        if question.startswith("Did"):
            answer = "y" if level_ma >= THRESHOLD_MA else "n"
        else:
            answer = "yes" if level_ma < COMFORT_MA else "no"
        answered.append((level_ma, answer))
        child.sendline(answer)


def test_calibrate_asks_the_pin_runs_on_the_glove_and_stores_it(tmp_path: Path) -> None:
    child, log = spawn(tmp_path)
    send(child, "calibrate sideways")
    child.expect_exact("calibrate 'sideways': give staircase or bisection, and dot 1-6 for one dot")
    send(child, "calibrate bisection")
    child.expect_exact("Clinician PIN:")
    child.sendline(PIN)
    child.expect_exact("clinician access granted")
    child.expect_exact(
        "Guided calibration of default, bisection, whole cell, never above 6 milliamps."
    )
    child.expect(QUESTION)  # the first stimulus, then its question
    first = float(child.match.group(2))
    send(child, "p")  # reading would stimulate too: refused while it runs
    child.expect_exact("the guided calibration is running: type y or n, cancel ends it")
    send(child, "status")
    child.expect_exact("guided calibration running, paused")
    child.sendline("n" if first < THRESHOLD_MA else "y")
    answered = participant(child)
    line = child.match.group(0)
    assert line.startswith("Calibration done: perception threshold"), line
    assert "Saved to profile default; its intensity is" in line
    send(child, "quit")
    child.expect(pexpect.EOF)
    child.close()
    assert len(answered) > 10
    # Spoken: the questions, never the PIN, and the result.
    said = spoken(log)
    assert said.count("Did you feel it? Yes or no.") >= 3
    assert said.count("Is it comfortable? Yes or no.") >= 3
    assert any(s.startswith("Calibration done") for s in said)
    assert PIN not in "".join(said)
    conn = sqlite3.connect(db_path(tmp_path))
    ((user, method, threshold_ma, comfort_ma, trials_json),) = conn.execute(
        "SELECT user, method, threshold_ma, comfort_max_ma, trials_json FROM calibrations"
    ).fetchall()
    conn.close()
    assert (user, method) == ("default", "bisection")
    assert abs(threshold_ma - THRESHOLD_MA) <= 0.1 and abs(comfort_ma - COMFORT_MA) <= 0.1
    assert len(json.loads(trials_json)) == len(answered) + 1
    with ProfileStore.open(db_path(tmp_path)) as store:
        profile = store.get("default")
        roles = {c.role for c in store.history("default") if c.action == "set"}
    assert profile.perception_threshold_ma == round(threshold_ma, 3)
    assert profile.comfort_max_ma == round(comfort_ma, 3)
    assert profile.perception_threshold_ma <= profile.intensity_ma <= profile.comfort_max_ma
    assert roles == {"clinician"}


def test_cancel_ends_a_run_and_stores_nothing(tmp_path: Path) -> None:
    child, _log = spawn(tmp_path)
    with ProfileStore.open(db_path(tmp_path)) as store:
        before = store.get("default")
    send(child, "clinician")
    child.expect_exact("Clinician PIN:")
    child.sendline(PIN)
    child.expect_exact("Ceilings of default: 6 milliamps, 30 minutes.")
    send(child, "g")  # the Comfort screen's G: no second PIN after clinician
    child.expect_exact("Guided calibration of default, staircase")
    participant(child, stop_after=3)
    send(child, "cancel")
    child.expect_exact("Guided calibration cancelled; nothing was stored.")
    send(child, "y")  # no run: the word does nothing harmful
    child.expect_exact("no calibration is running")
    send(child, "quit")
    child.expect(pexpect.EOF)
    conn = sqlite3.connect(db_path(tmp_path))
    assert conn.execute("SELECT COUNT(*) FROM calibrations").fetchone() == (0,)
    conn.close()
    with ProfileStore.open(db_path(tmp_path)) as store:
        assert store.get("default") == before


def test_the_emergency_stop_ends_a_run(tmp_path: Path) -> None:
    child, _log = spawn(tmp_path)
    send(child, "calibrate dot 2")
    child.expect_exact("Clinician PIN:")
    child.sendline(PIN)
    child.expect_exact("Guided calibration of default, staircase, dot 2 alone, never above")
    child.expect(QUESTION)
    send(child, "x")
    child.expect_exact("Guided calibration stopped by the emergency stop; nothing was stored.")
    send(child, "quit")
    child.expect(pexpect.EOF)


def _log_sessions(db: Path, user: str) -> None:
    t0 = time.time() - 86400
    for day, current_ma in enumerate((1.5, 2.0, 2.5)):
        log = SessionLog(db)
        start = t0 + day * 3600
        s = log.start(ev.SessionStart(user, "glove-1", {}, "braille", start))
        for i in range(20):
            s.record(ev.WordPresented(f"w{i}", t_unix_s=start + i))
            s.record(ev.ElectrodeSummary(1, current_ma, current_ma, 70.0, 40.0, start + i))
        s.record(ev.ComfortRating(4, t_unix_s=start + 5))
        s.record(ev.SessionEnd("ended", t_unix_s=start + 20))
        assert log.close()


def test_charts_prints_the_clinician_screens_summaries_behind_the_pin(tmp_path: Path) -> None:
    child, log = spawn(tmp_path)
    _log_sessions(db_path(tmp_path), "default")
    _log_sessions(db_path(tmp_path), "someone-else")
    conn = open_database(db_path(tmp_path))
    expected = [
        c.summary for c in charts_for(SessionStore(conn, Viewer.clinician()).user_series("default"))
    ]
    conn.close()
    assert expected[0] == "intensity: 3 sessions, from 1.5 to 2.5 milliamps, rising"
    send(child, "charts")
    child.expect_exact("Clinician PIN:")
    child.sendline("0000")
    child.expect_exact("wrong PIN, 2 tries left")
    send(child, "charts")
    child.expect_exact("Clinician PIN:")
    child.sendline(PIN)
    child.expect_exact("Sessions of default: 3, oldest first.")
    for summary in expected:
        child.expect_exact(summary)
    send(child, "quit")
    child.expect(pexpect.EOF)
    assert expected[0] in spoken(log)


def test_charts_for_a_user_with_no_sessions(tmp_path: Path) -> None:
    child, _log = spawn(tmp_path)
    conn = open_database(db_path(tmp_path))
    ClinicianAccess(conn).audit_trail()  # the log exists, but holds no sessions
    conn.close()
    send(child, "clinician")
    child.expect_exact("Clinician PIN:")
    child.sendline(PIN)
    child.expect_exact("clinician access granted")
    send(child, "charts")
    child.expect_exact("default: no sessions logged yet")
    send(child, "quit")
    child.expect(pexpect.EOF)
