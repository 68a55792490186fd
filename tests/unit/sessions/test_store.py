"""Reading the log: summaries, wpm with pauses, interrupted sessions, who may see what."""

from __future__ import annotations

import sqlite3
import time
from pathlib import Path

import pytest

from app.sessions import events as ev
from app.sessions.errors import SessionNotFound
from app.sessions.store import SessionStore, Viewer, parse_since, used_today_s
from app.sessions.writer import SessionLog


def _session(log: SessionLog, user: str, t0: float, words: int, pause_s: float = 0.0) -> None:
    s = log.start(ev.SessionStart(user, "glove-1", {"intensity_ma": 2.0}, "braille", t0))
    for i in range(words):
        s.record(ev.WordPresented(f"w{i}", t_unix_s=t0 + i))
        s.record(ev.ElectrodeSummary(1, 1.0 + i % 2, 2.5, 70.0, 40.0, t_unix_s=t0 + i))
    if pause_s:
        s.record(ev.Pause(True, t_unix_s=t0 + words))
        s.record(ev.Pause(False, t_unix_s=t0 + words + pause_s))
    s.record(ev.ComfortRating(4, t_unix_s=t0 + 1))
    s.record(ev.ComfortRating(2, t_unix_s=t0 + 2))
    s.record(ev.SessionEnd("ended", t_unix_s=t0 + words + pause_s))


def test_summary_counts_what_happened(db_path: Path, conn: sqlite3.Connection) -> None:
    log = SessionLog(db_path)
    t0 = time.time() - 3600
    _session(log, "ana", t0, 60, pause_s=30.0)
    assert log.close()
    [s] = SessionStore(conn, Viewer.clinician()).list_sessions()
    assert s.status == "ended"
    assert s.duration_s == pytest.approx(90.0)
    assert s.paused_s == pytest.approx(30.0)
    # 60 words in 60 s of reading (the pause does not count): 60 wpm.
    assert s.reading_speed_wpm == pytest.approx(60.0)
    assert s.comfort_mean == pytest.approx(3.0)
    assert s.mean_current_ma == pytest.approx(1.5)
    assert s.max_current_ma == pytest.approx(2.5)


def test_a_session_cut_short_shows_as_interrupted(conn: sqlite3.Connection) -> None:
    t0 = time.time() - 600
    conn.execute(
        "INSERT INTO sessions (user, device_id, mode, profile_json, started_unix_s,"
        " last_seen_unix_s) VALUES ('ana', 'g', 'braille', '{}', ?, ?)",
        (t0, t0 + 120),
    )
    [s] = SessionStore(conn, Viewer.of_user("ana")).list_sessions()
    assert s.status == "interrupted"
    assert s.duration_s == pytest.approx(120.0)


def test_a_user_sees_only_their_own_sessions(db_path: Path, conn: sqlite3.Connection) -> None:
    log = SessionLog(db_path)
    t0 = time.time() - 7200
    _session(log, "ana", t0, 5)
    _session(log, "ben", t0 + 100, 7)
    assert log.close()
    ana = SessionStore(conn, Viewer.of_user("ana"))
    assert [s.user for s in ana.list_sessions()] == ["ana"]
    assert ana.list_sessions(user="ben") == []
    ben_id = SessionStore(conn, Viewer.of_user("ben")).list_sessions()[0].id
    with pytest.raises(SessionNotFound):
        ana.detail(ben_id)
    with pytest.raises(SessionNotFound):
        ana.electrode_series(ben_id)
    with pytest.raises(SessionNotFound):
        ana.words(ben_id)
    assert ana.users() == ["ana"]
    clinician = SessionStore(conn, Viewer.clinician())
    assert clinician.users() == ["ana", "ben"]
    assert [s.words_presented for s in clinician.list_sessions()] == [5, 7]
    assert clinician.detail(ben_id)["words_presented"] == 7


def test_series_for_charts(db_path: Path, conn: sqlite3.Connection) -> None:
    log = SessionLog(db_path)
    t0 = time.time() - 7200
    _session(log, "ana", t0, 10)
    _session(log, "ana", t0 + 1000, 20)
    assert log.close()
    store = SessionStore(conn, Viewer.of_user("ana"))
    series = store.user_series("ana")
    assert len(series["session_id"]) == 2
    assert series["comfort_mean"] == [3.0, 3.0]
    assert series["reading_speed_wpm"] == [pytest.approx(60.0), pytest.approx(60.0)]
    by_electrode = store.electrode_series(series["session_id"][1])
    assert list(by_electrode) == [1]
    assert by_electrode[1]["t_s"][:3] == [
        pytest.approx(0.0),
        pytest.approx(1.0),
        pytest.approx(2.0),
    ]
    assert len(by_electrode[1]["mean_current_ma"]) == 20


def test_since_filters_and_parses(db_path: Path, conn: sqlite3.Connection) -> None:
    log = SessionLog(db_path)
    _session(log, "ana", parse_since("2026-01-05T10:00:00+00:00"), 3)
    _session(log, "ana", parse_since("2026-02-05T10:00:00+00:00"), 4)
    assert log.close()
    store = SessionStore(conn, Viewer.clinician())
    assert [
        s.words_presented for s in store.list_sessions(since_unix_s=parse_since("2026-02-01"))
    ] == [4]
    with pytest.raises(ValueError):
        parse_since("last tuesday")


def test_daily_use_counts_only_today(db_path: Path, conn: sqlite3.Connection) -> None:
    log = SessionLog(db_path)
    now = time.time()
    _session(log, "ana", now - 86400 * 2, 100)  # two days ago
    _session(log, "ana", now - 300, 120)  # 120 s today
    _session(log, "ben", now - 300, 60)
    assert log.close()
    assert used_today_s(conn, "ana", now) == pytest.approx(120.0, abs=1.0)
    assert used_today_s(conn, "nobody", now) == 0.0
