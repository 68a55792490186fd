"""Whatever mix of sessions and records is logged, the database ends up holding exactly it."""

from __future__ import annotations

import sqlite3
import tempfile
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st

from app.sessions import events as ev
from app.sessions.writer import SessionHandle, SessionLog

op = st.one_of(
    st.tuples(st.just("start"), st.sampled_from(["ana", "ben", "cleo"])),
    st.tuples(st.just("word"), st.text("abcdefgh", min_size=1, max_size=6)),
    st.tuples(st.just("sample"), st.integers(1, 8)),
    st.tuples(st.just("comfort"), st.integers(1, 5)),
    st.tuples(st.just("fault"), st.sampled_from(["open", "short", "overcurrent"])),
    st.tuples(st.just("end"), st.just("")),
    st.tuples(st.just("flush"), st.just("")),
)


@settings(max_examples=25, deadline=None)
@given(st.lists(op, max_size=60), st.sampled_from([0.01, 0.5]))
def test_the_database_holds_exactly_what_was_logged(
    ops: list[tuple[str, object]], flush_interval_s: float
) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        db = Path(tmp) / "fe.sqlite3"
        log = SessionLog(db, flush_interval_s=flush_interval_s)
        sessions: list[tuple[SessionHandle, str]] = []
        expected: dict[int, dict[str, list[object]]] = {}
        current: SessionHandle | None = None
        for kind, arg in ops:
            if kind == "start":
                current = log.start(ev.SessionStart(str(arg), "g", {"n": len(sessions)}))
                sessions.append((current, str(arg)))
                expected[current.token] = {"words": [], "samples": [], "comfort": [], "faults": []}
                continue
            if kind == "flush":
                assert log.flush()
                continue
            if current is None or current.ended:
                continue
            want = expected[current.token]
            if kind == "word":
                current.record(ev.WordPresented(str(arg)))
                want["words"].append(arg)
            elif kind == "sample":
                current.record(ev.ElectrodeSummary(int(arg), 1.0, 2.0, 50.0, 30.0))  # type: ignore[call-overload]
                want["samples"].append(arg)
            elif kind == "comfort":
                current.record(ev.ComfortRating(int(arg)))  # type: ignore[call-overload]
                want["comfort"].append(arg)
            elif kind == "fault":
                current.record(ev.Fault(str(arg)))
                want["faults"].append(arg)
            elif kind == "end":
                current.end()
        assert log.close()
        if not sessions:
            return
        conn = sqlite3.connect(db)
        try:
            assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
            rows = conn.execute(
                "SELECT id, user, ended_unix_s FROM sessions ORDER BY id"
            ).fetchall()
            assert [r[1] for r in rows] == [user for _h, user in sessions]
            for (handle, _user), (sid, _u, ended) in zip(sessions, rows, strict=True):
                assert handle.session_id == sid
                assert (ended is not None) == handle.ended
                want = expected[handle.token]
                assert _column(conn, "word", "words", sid) == want["words"]
                assert _column(conn, "electrode", "electrode_samples", sid) == want["samples"]
                assert _column(conn, "rating", "comfort_ratings", sid) == want["comfort"]
                assert _column(conn, "code", "session_events", sid) == want["faults"]
        finally:
            conn.close()


def _column(conn: sqlite3.Connection, column: str, table: str, session_id: int) -> list[object]:
    sql = f"SELECT {column} FROM {table} WHERE session_id = ? ORDER BY rowid"
    return [r[0] for r in conn.execute(sql, (session_id,))]
