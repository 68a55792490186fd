"""The session log writer: what lands in the database, when, and that callers never wait."""

from __future__ import annotations

import stat
import threading
import time
from pathlib import Path

from app.sessions import events as ev
from app.sessions.schema import open_database
from app.sessions.writer import SessionLog
from tests.unit.sessions.conftest import wait_for


def _start(user: str = "ana") -> ev.SessionStart:
    return ev.SessionStart(user, "glove-7", {"intensity_ma": 2.5, "grade": 2}, "both")


def test_every_kind_of_record_lands_in_its_table(db_path: Path, reader) -> None:
    log = SessionLog(db_path)
    s = log.start(_start())
    s.record(ev.ElectrodeSummary(3, 1.25, 1.9, 66.0, 52.5))
    s.record(ev.WordPresented("cat", (9, 1, 30)))
    s.record(ev.Pause(True, "user"))
    s.record(ev.Pause(False))
    s.record(ev.ModeChanged("audio"))
    s.record(ev.IntensityChanged(2.0, electrode=3))
    s.record(ev.Fault("open_electrode", "electrode 4 open", electrode=4))
    s.record(ev.EmergencyStop("key"))
    s.record(ev.ComfortRating(2, via="voice"))
    s.record(ev.AdverseEvent("redness", "left index, faint"))
    s.end("user")
    assert log.close()
    assert reader("SELECT user, device_id, mode, end_reason FROM sessions") == [
        ("ana", "glove-7", "both", "user")
    ]
    assert reader("SELECT electrode, mean_current_ma, impedance_kohm FROM electrode_samples") == [
        (3, 1.25, 52.5)
    ]
    assert reader("SELECT word, cells FROM words") == [("cat", "9 1 30")]
    assert reader("SELECT kind, code, value, electrode FROM session_events ORDER BY rowid") == [
        ("pause", "user", None, None),
        ("resume", "", None, None),
        ("mode", "audio", None, None),
        ("intensity", "", 2.0, 3),
        ("fault", "open_electrode", None, 4),
        ("emergency_stop", "key", None, None),
    ]
    assert reader("SELECT rating, via FROM comfort_ratings") == [(2, "voice")]
    assert reader("SELECT kind, note FROM adverse_events") == [("redness", "left index, faint")]
    for f in db_path.parent.glob(db_path.name + "*"):  # the database, its WAL and index
        assert stat.S_IMODE(f.stat().st_mode) == 0o600, f.name


def test_records_are_committed_within_a_second_without_any_flush(db_path: Path, reader) -> None:
    log = SessionLog(db_path)
    s = log.start(_start())
    t0 = time.monotonic()
    s.record(ev.WordPresented("one"))
    assert wait_for(lambda: reader("SELECT COUNT(*) FROM words")[0][0] == 1, 1.0)
    assert time.monotonic() - t0 <= 1.0
    # The session's row is "seen" while it runs, so a crash still shows how long it lasted.
    first_seen = reader("SELECT last_seen_unix_s FROM sessions")[0][0]
    assert wait_for(lambda: reader("SELECT last_seen_unix_s FROM sessions")[0][0] > first_seen)
    log.close()


def test_an_emergency_stop_is_saved_at_once(db_path: Path, reader) -> None:
    log = SessionLog(db_path, flush_interval_s=30.0)  # only urgency can make it land early
    s = log.start(_start())
    s.record(ev.WordPresented("ordinary"))
    time.sleep(0.2)
    assert not db_path.exists() or reader("SELECT COUNT(*) FROM session_events")[0][0] == 0
    s.record(ev.EmergencyStop("voice"))
    assert wait_for(lambda: reader("SELECT kind FROM session_events") == [("emergency_stop",)], 2.0)
    assert reader("SELECT word FROM words") == [("ordinary",)]  # and what came before it
    log.close()


def test_a_stalled_disk_never_makes_the_caller_wait(db_path: Path, reader) -> None:
    release = threading.Event()

    def slow_connect(path: Path):  # the disk hangs for a while on the first write
        release.wait(10)
        return open_database(path)

    got: list[ev.LogEvent] = []
    log = SessionLog(db_path, on_event=got.append, queue_size=50, connect=slow_connect)
    s = log.start(_start())
    worst_s, accepted = 0.0, 0
    for i in range(500):
        t0 = time.perf_counter()
        accepted += s.record(ev.ElectrodeSummary(i % 6 + 1, 1.0, 1.5, 50.0, 30.0))
        worst_s = max(worst_s, time.perf_counter() - t0)
    # Far below the 10 s stall; what remains is the GIL (5 ms switch interval) on a busy machine.
    assert worst_s < 0.05, f"a record took {worst_s * 1000:.1f} ms"
    assert accepted < 500  # the queue filled and the rest was dropped, not waited for
    release.set()
    assert log.flush(5.0)
    log.close()
    dropped = [e for e in got if isinstance(e, ev.LogRecordsDropped)]
    assert sum(e.count for e in dropped) == 500 - accepted
    assert reader("SELECT COUNT(*) FROM electrode_samples")[0][0] == accepted


def test_a_broken_listener_does_not_stop_the_log(db_path: Path, reader) -> None:
    def listener(_e: ev.LogEvent) -> None:
        raise RuntimeError("listener bug")

    log = SessionLog(db_path, on_event=listener, queue_size=2)
    s = log.start(_start())
    for _ in range(20):
        s.record(ev.WordPresented("x"))
    s2 = None
    assert log.flush()
    s2 = log.start(_start("ben"))
    s2.record(ev.WordPresented("still logging"))
    assert log.close()
    assert ("still logging",) in reader("SELECT word FROM words")


def test_sessions_get_their_ids_and_close_ends_nothing_silently(db_path: Path, reader) -> None:
    log = SessionLog(db_path)
    a = log.start(_start("ana"))
    b = log.start(_start("ben"))
    a.record(ev.WordPresented("a1"))
    b.record(ev.WordPresented("b1"))
    assert log.flush()
    assert a.session_id is not None and b.session_id is not None and a.session_id != b.session_id
    log.close()
    assert reader("SELECT s.user, w.word FROM words w JOIN sessions s ON s.id = w.session_id"
                  " ORDER BY s.user") == [("ana", "a1"), ("ben", "b1")]  # fmt: skip
    # Neither ended: a reader of the log sees them without an end, not as ended.
    assert reader("SELECT COUNT(*) FROM sessions WHERE ended_unix_s IS NULL")[0][0] == 2


def test_numpy_values_are_saved_and_a_malformed_record_costs_only_itself(
    db_path: Path, reader
) -> None:
    import numpy as np
    import pytest

    got: list[ev.LogEvent] = []
    log = SessionLog(db_path, on_event=got.append)
    s = log.start(_start())
    s.record(ev.ElectrodeSummary(np.int64(2), np.float32(1.5), 2.0, 60.0, 30.0))  # type: ignore[arg-type]
    s.record(ev.WordPresented("fine"))
    s.record(ev.ElectrodeSummary(object(), 1.0, 1.0, 1.0, 1.0))  # type: ignore[arg-type]
    s.record(ev.WordPresented("also fine"))
    with pytest.raises(TypeError):
        s.record("not a record")  # type: ignore[arg-type]
    assert log.flush()
    s.record(ev.WordPresented("and after"))
    s.end()
    assert s.record(ev.WordPresented("after the end")) is False  # not logged, not raised
    assert log.close()
    assert log.start(_start()).record(ev.WordPresented("after close")) is False
    assert reader("SELECT electrode, mean_current_ma FROM electrode_samples") == [(2, 1.5)]
    assert reader("SELECT word FROM words ORDER BY rowid") == [
        ("fine",),
        ("also fine",),
        ("and after",),
    ]
    assert sum(e.count for e in got if isinstance(e, ev.LogRecordsDropped)) == 1


def test_an_unwritable_place_is_reported_and_reading_goes_on(tmp_path: Path) -> None:
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("a file where the data folder should be")
    got: list[ev.LogEvent] = []
    log = SessionLog(blocker / "fe.sqlite3", on_event=got.append, retry_s=0.1)
    s = log.start(_start())
    assert s.record(ev.WordPresented("read on"))
    assert not log.flush(2.0)
    assert any(isinstance(e, ev.LogWriteFailed) for e in got)
    assert log._thread.is_alive()  # the writer is still there, retrying
    assert s.record(ev.EmergencyStop("key"))
    assert not log.close(2.0)  # and says that records could not be saved
