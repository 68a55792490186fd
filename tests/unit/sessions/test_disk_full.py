"""A full disk: nothing corrupted, the user told, stimulation's side never blocked, no loss."""

from __future__ import annotations

import sqlite3
import time
from pathlib import Path

from app.sessions import events as ev
from app.sessions.notify import announce_log_events
from app.sessions.schema import open_database
from app.sessions.writer import SessionLog
from drivers.speech.base import RecordingSpeech
from tests.unit.sessions.conftest import wait_for


def test_disk_full_is_reported_survived_and_recovered(db_path: Path, reader) -> None:
    assert sqlite3.threadsafety == 3  # serialized: the test may touch the writer's connection
    conns: list[sqlite3.Connection] = []

    def small_disk(path: Path) -> sqlite3.Connection:
        conn = open_database(path)
        pages = conn.execute("PRAGMA page_count").fetchone()[0]
        conn.execute(f"PRAGMA max_page_count = {pages + 8}")  # a few pages left, then "full"
        conns.append(conn)
        return conn

    got: list[ev.LogEvent] = []
    speech = RecordingSpeech()
    log = SessionLog(
        db_path,
        on_event=announce_log_events(speech, got.append),
        retry_s=0.2,
        connect=small_disk,
    )
    s = log.start(ev.SessionStart("ana", "glove-1", {}, "braille"))
    s.record(ev.WordPresented("before"))
    assert log.flush()

    call_s: list[float] = []
    sent = 0
    deadline = time.monotonic() + 10
    while not any(isinstance(e, ev.LogDiskFull) for e in got) and time.monotonic() < deadline:
        for e in range(1, 7):
            t0 = time.perf_counter()
            assert s.record(ev.ElectrodeSummary(e, 1.0, 1.4, 60.0, 35.0))
            call_s.append(time.perf_counter() - t0)
            sent += 1
        time.sleep(0.001)
    full = [e for e in got if isinstance(e, ev.LogDiskFull)]
    assert full, "the disk never filled"
    assert full[0].pending_records > 0
    # Never waited on the full disk: a call that waited for the writer would take its retry
    # (0.2 s) every time. A loaded machine stalls a call now and then for the GIL or the
    # scheduler (once 0.2 s in a full test run beside other work), so a few slow calls are
    # allowed, not a slow habit.
    slow = [t for t in call_s if t > 0.05]
    assert len(slow) <= max(2, len(call_s) // 100), (len(slow), len(call_s))
    s.record(ev.EmergencyStop("key"))  # safety records keep being accepted while full
    sent_while_full = 0
    for _ in range(50):
        s.record(ev.WordPresented("during"))
        sent_while_full += 1
    time.sleep(0.5)

    # The database is intact and still holds what was saved before it filled.
    assert reader("PRAGMA integrity_check") == [("ok",)]
    assert reader("SELECT word FROM words") == [("before",)]
    assert speech.texts[0].startswith("Warning: the disk is full")
    assert len([t for t in speech.texts if "disk is full" in t]) == 1  # said once, not per retry

    conns[0].execute("PRAGMA max_page_count = 1000000")  # space freed
    assert wait_for(lambda: any(isinstance(e, ev.LogRecovered) for e in got), 5.0)
    s.end()
    assert log.close()
    assert speech.texts[-1] == "The session is being saved again."
    # Nothing that was accepted was lost: it waited in memory and landed after the recovery.
    assert reader("SELECT COUNT(*) FROM electrode_samples")[0][0] == sent
    assert reader("SELECT COUNT(*) FROM words WHERE word = 'during'")[0][0] == sent_while_full
    assert reader("SELECT kind FROM session_events") == [("emergency_stop",)]
    assert reader("SELECT end_reason FROM sessions") == [("ended",)]
    assert reader("PRAGMA integrity_check") == [("ok",)]


def test_memory_stays_bounded_while_the_disk_is_full(db_path: Path, reader) -> None:
    def full_disk(path: Path) -> sqlite3.Connection:
        conn = open_database(path)
        conn.execute(f"PRAGMA max_page_count = {conn.execute('PRAGMA page_count').fetchone()[0]}")
        return conn

    got: list[ev.LogEvent] = []
    log = SessionLog(db_path, on_event=got.append, max_pending=100, connect=full_disk)
    s = log.start(ev.SessionStart("ana", "glove-1", {}, "braille"))
    assert wait_for(
        lambda: (
            s.record(ev.ElectrodeSummary(1, 1.0, 1.4, 60.0, 35.0))
            and any(isinstance(e, ev.LogDiskFull) for e in got)
        )
    )
    for _ in range(300):
        s.record(ev.ElectrodeSummary(1, 1.0, 1.4, 60.0, 35.0))
    s.record(ev.AdverseEvent("pain", "kept even when memory is bounded"))
    assert not log.flush(2.0)  # cannot be saved: the disk is full
    # The writer reports drops from its own thread on its next pass: give it that time.
    assert wait_for(
        lambda: sum(e.count for e in got if isinstance(e, ev.LogRecordsDropped)) >= 200,
        timeout_s=15.0,
    )
    assert len(log._pending) <= 102  # the bound, plus the adverse event
    assert any(isinstance(r, ev.AdverseEvent) for _t, r in log._pending)
    log.close(1.0)
    assert reader("PRAGMA integrity_check") == [("ok",)]
