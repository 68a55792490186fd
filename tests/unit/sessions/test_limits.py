"""Prolonged-use limits: warnings ahead, and at the limit stimulation ramps down and stops."""

from __future__ import annotations

import sqlite3
import time
from pathlib import Path

import pytest

from app.sessions import events as ev
from app.sessions.access import ClinicianAccess
from app.sessions.errors import InvalidLimit
from app.sessions.limits import (
    UsageLimits,
    UsageMonitor,
    load_limits,
    ramp_down_and_stop,
    save_limits,
)
from app.sessions.simulated import SimulatedParticipant
from app.sessions.writer import SessionLog
from drivers.speech.base import RecordingSpeech


class Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


class RecordingStimulator(SimulatedParticipant):
    def __init__(self) -> None:
        super().__init__()
        self.levels: list[float] = []

    def set_intensity_ma(self, intensity_ma: float, electrode: int | None = None) -> None:
        super().set_intensity_ma(intensity_ma, electrode)
        self.levels.append(intensity_ma)


def test_session_limit_warns_then_ramps_down_and_stops(db_path: Path, reader) -> None:
    clock, speech, glove = Clock(), RecordingSpeech(), RecordingStimulator()
    log = SessionLog(db_path)
    session = log.start(ev.SessionStart("ana", "glove-1", {}, "braille"))
    glove.set_intensity_ma(3.0)
    monitor = UsageMonitor(
        UsageLimits(max_session_s=600, warn_before_s=(300, 60)),
        speech,
        on_limit=lambda _n: ramp_down_and_stop(glove, 3.0, sleep=lambda _s: None),
        record=session.record,
        clock=clock,
    )
    notices = []
    for second in range(0, 700):
        clock.t = 100.0 + second
        n = monitor.tick()
        if n:
            notices.append((second, n))
    assert [(s, n.limit, n.reached) for s, n in notices] == [
        (300, "session", False),
        (540, "session", False),
        (600, "session", True),
    ]
    assert speech.texts == [
        "Reading time: 5 minutes left this session.",
        "Reading time: 1 minute left this session.",
        "Session time limit reached. Stimulation is stopping now.",
    ]
    # Ramped down in steps to zero, never up, then stopped.
    ramp = glove.levels[1:]
    assert ramp == sorted(ramp, reverse=True) and ramp[-1] == 0.0 and len(ramp) == 10
    assert glove.stops == 1 and glove.intensity_ma == 0.0
    session.end("limit")
    assert log.close()
    assert reader("SELECT kind, code FROM session_events ORDER BY rowid") == [
        ("limit_warning", "session"),
        ("limit_warning", "session"),
        ("limit_reached", "session"),
    ]


def test_daily_total_counts_earlier_sessions(conn: sqlite3.Connection) -> None:
    clock, speech = Clock(), RecordingSpeech()
    now = time.time()
    conn.execute(
        "INSERT INTO sessions (user, device_id, mode, profile_json, started_unix_s,"
        " last_seen_unix_s, ended_unix_s) VALUES ('ana', 'g', 'braille', '{}', ?, ?, ?)",
        (now - 3000, now - 1200, now - 1200),  # 30 minutes earlier today
    )
    access = ClinicianAccess(conn)
    save_limits(conn, "ana", UsageLimits(daily_total_s=1900, warn_before_s=(60,)), access)
    stopped: list[ev.LimitNotice] = []
    monitor = UsageMonitor.for_user(conn, "ana", speech, stopped.append, clock=clock)
    assert monitor is not None and monitor.may_start()
    monitor.tick()
    clock.t += 40  # 1800 + 40 s: 60 s left today
    assert monitor.tick() is not None
    assert speech.texts == ["Reading time: 1 minute left today."]
    clock.t += 61
    monitor.tick()
    assert [n.limit for n in stopped] == ["daily"]
    assert speech.texts[-1] == "Daily reading time limit reached. Stimulation is stopping now."
    assert monitor.tick() is None  # stopped once, not on every tick


def test_limits_are_stored_and_audited(conn: sqlite3.Connection) -> None:
    access = ClinicianAccess(conn)
    save_limits(conn, "ana", UsageLimits(1800, 3600, (300, 60)), access)
    save_limits(conn, "ana", UsageLimits(1200, 3600, (120,)), access)
    assert load_limits(conn, "ana") == UsageLimits(1200, 3600, (120.0,))
    assert load_limits(conn, "ben") is None
    trail = access.audit_trail("ana")
    assert [a["action"] for a in trail] == ["limits_set", "limits_set"]
    assert trail[1]["detail"]["old"]["max_session_s"] == 1800
    assert trail[1]["detail"]["new"]["max_session_s"] == 1200


def test_nonsense_limits_are_refused() -> None:
    with pytest.raises(InvalidLimit):
        UsageLimits(max_session_s=0)
    with pytest.raises(InvalidLimit):
        UsageLimits(daily_total_s=-5)
    with pytest.raises(InvalidLimit):
        UsageLimits(max_session_s=60, warn_before_s=(0,))


def test_no_limits_means_no_monitor(conn: sqlite3.Connection) -> None:
    assert UsageMonitor.for_user(conn, "ana", RecordingSpeech(), lambda _n: None) is None


def test_the_monitor_thread_stops_stimulation_on_its_own() -> None:
    glove, speech = RecordingStimulator(), RecordingSpeech()
    glove.set_intensity_ma(2.0)
    monitor = UsageMonitor(
        UsageLimits(max_session_s=0.3, warn_before_s=(10,)),
        speech,
        on_limit=lambda _n: ramp_down_and_stop(glove, 2.0, duration_s=0.05),
    )
    monitor.start(period_s=0.05)
    deadline = time.monotonic() + 3
    while glove.stops == 0 and time.monotonic() < deadline:
        time.sleep(0.02)
    monitor.halt()
    assert glove.stops == 1 and glove.intensity_ma == 0.0
    assert speech.texts[-1].startswith("Session time limit reached")
