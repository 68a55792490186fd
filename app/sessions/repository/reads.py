"""The store's queries on the session log (SQLite): rows in, no interpretation.

:class:`app.sessions.store.SessionStore` turns these rows into summaries (status, durations,
reading speed) and documents; which sessions a viewer may see is decided here, in the WHERE.
"""

from __future__ import annotations

import datetime as dt
import sqlite3
import time
from collections.abc import Iterator
from typing import Any


def visible(viewer_user: str | None, user: str | None) -> tuple[str, list[object]]:
    """The WHERE clause that keeps a viewer (one user, or None: a clinician) to their own."""
    if viewer_user is not None:
        if user is not None and user != viewer_user:
            return "0", []  # asking for another user's sessions finds none
        return "user = ?", [viewer_user]
    if user is not None:
        return "user = ?", [user]
    return "1", []


def session_ids(
    conn: sqlite3.Connection,
    viewer_user: str | None,
    user: str | None = None,
    since_unix_s: float | None = None,
) -> list[int]:
    where, params = visible(viewer_user, user)
    if since_unix_s is not None:
        where += " AND started_unix_s >= ?"
        params.append(since_unix_s)
    rows = conn.execute(
        f"SELECT id FROM sessions WHERE {where} ORDER BY started_unix_s, id", params
    )
    return [int(r[0]) for r in rows]


def users(conn: sqlite3.Connection, viewer_user: str | None) -> list[str]:
    where, params = visible(viewer_user, None)
    rows = conn.execute(f"SELECT DISTINCT user FROM sessions WHERE {where}", params)
    return sorted(r[0] for r in rows)


def may_see(conn: sqlite3.Connection, viewer_user: str | None, session_id: int) -> bool:
    where, params = visible(viewer_user, None)
    row = conn.execute(
        f"SELECT id FROM sessions WHERE id = ? AND {where}", [session_id, *params]
    ).fetchone()
    return row is not None


def _grouped(
    conn: sqlite3.Connection, expr: str, table: str, where: str, ids: list[int]
) -> dict[int, Any]:
    marks = ",".join("?" * len(ids))
    sql = (
        f"SELECT session_id, {expr} FROM {table} WHERE {where} AND session_id IN ({marks})"
        " GROUP BY session_id"
    )
    return {r[0]: r[1] for r in conn.execute(sql, ids)}


def summary_parts(conn: sqlite3.Connection, ids: list[int]) -> Iterator[dict[str, Any]]:
    """Per chunk of session ids: each session's row and its records' aggregates."""
    for chunk in [ids[i : i + 500] for i in range(0, len(ids), 500)]:
        marks = ",".join("?" * len(chunk))
        pauses: dict[int, list[tuple[float, str]]] = {}
        for r in conn.execute(
            "SELECT session_id, t_unix_s, kind FROM session_events WHERE kind IN"
            f" ('pause', 'resume') AND session_id IN ({marks}) ORDER BY t_unix_s",
            chunk,
        ):
            pauses.setdefault(r[0], []).append((r[1], r[2]))
        yield {
            "words": _grouped(conn, "COUNT(*)", "words", "1", chunk),
            "faults": _grouped(conn, "COUNT(*)", "session_events", "kind = 'fault'", chunk),
            "stops": _grouped(conn, "COUNT(*)", "session_events", "kind = 'emergency_stop'", chunk),
            "comfort": _grouped(conn, "AVG(rating)", "comfort_ratings", "1", chunk),
            "adverse": _grouped(conn, "COUNT(*)", "adverse_events", "1", chunk),
            "stim": {
                r[0]: tuple(r[1:])
                for r in conn.execute(
                    "SELECT session_id, AVG(mean_current_ma), MAX(max_current_ma),"
                    f" AVG(impedance_kohm) FROM electrode_samples WHERE session_id IN ({marks})"
                    " GROUP BY session_id",
                    chunk,
                )
            },
            "pauses": pauses,
            # (id, user, device_id, mode, started, last_seen, ended, end_reason)
            "sessions": [
                tuple(r)
                for r in conn.execute(
                    "SELECT id, user, device_id, mode, started_unix_s, last_seen_unix_s,"
                    f" ended_unix_s, end_reason FROM sessions WHERE id IN ({marks})"
                    " ORDER BY started_unix_s, id",
                    chunk,
                )
            ],
        }


def profile_json(conn: sqlite3.Connection, session_id: int) -> str:
    row = conn.execute("SELECT profile_json FROM sessions WHERE id = ?", (session_id,)).fetchone()
    return str(row[0])


def started_unix_s(conn: sqlite3.Connection, session_id: int) -> float:
    row = conn.execute("SELECT started_unix_s FROM sessions WHERE id = ?", (session_id,)).fetchone()
    return float(row[0])


def events(conn: sqlite3.Connection, session_id: int) -> list[tuple[Any, ...]]:
    """(t_unix_s, kind, code, detail, value, electrode), oldest first."""
    return [
        tuple(r)
        for r in conn.execute(
            "SELECT t_unix_s, kind, code, detail, value, electrode FROM session_events"
            " WHERE session_id = ? ORDER BY t_unix_s",
            (session_id,),
        )
    ]


def comfort_ratings(conn: sqlite3.Connection, session_id: int) -> list[tuple[Any, ...]]:
    """(t_unix_s, rating, via), oldest first."""
    return [
        tuple(r)
        for r in conn.execute(
            "SELECT t_unix_s, rating, via FROM comfort_ratings WHERE session_id = ?"
            " ORDER BY t_unix_s",
            (session_id,),
        )
    ]


def adverse_events(conn: sqlite3.Connection, session_id: int) -> list[tuple[Any, ...]]:
    """(t_unix_s, kind, note), oldest first."""
    return [
        tuple(r)
        for r in conn.execute(
            "SELECT t_unix_s, kind, note FROM adverse_events WHERE session_id = ?"
            " ORDER BY t_unix_s",
            (session_id,),
        )
    ]


def electrode_totals(conn: sqlite3.Connection, session_id: int) -> list[tuple[Any, ...]]:
    """Per electrode: (electrode, seconds, mean mA, peak mA, mean V, mean kΩ)."""
    return [
        tuple(r)
        for r in conn.execute(
            "SELECT electrode, COUNT(*), AVG(mean_current_ma), MAX(max_current_ma),"
            " AVG(voltage_v), AVG(impedance_kohm) FROM electrode_samples"
            " WHERE session_id = ? GROUP BY electrode ORDER BY electrode",
            (session_id,),
        )
    ]


def recognition_tests_of(conn: sqlite3.Connection, session_id: int) -> list[tuple[Any, ...]]:
    """(id, kind, accuracy, mean_response_s) of the tests run in a session."""
    return [
        tuple(r)
        for r in conn.execute(
            "SELECT id, kind, accuracy, mean_response_s FROM recognition_tests"
            " WHERE session_id = ? ORDER BY id",
            (session_id,),
        )
    ]


def words(conn: sqlite3.Connection, session_id: int) -> list[tuple[float, str]]:
    return [
        (r[0], r[1])
        for r in conn.execute(
            "SELECT t_unix_s, word FROM words WHERE session_id = ? ORDER BY t_unix_s",
            (session_id,),
        )
    ]


def electrode_samples(conn: sqlite3.Connection, session_id: int) -> list[tuple[Any, ...]]:
    """(electrode, t_unix_s, mean_current_ma, impedance_kohm), by electrode then time."""
    return [
        tuple(r)
        for r in conn.execute(
            "SELECT electrode, t_unix_s, mean_current_ma, impedance_kohm FROM electrode_samples"
            " WHERE session_id = ? ORDER BY electrode, t_unix_s",
            (session_id,),
        )
    ]


def used_today_s(conn: sqlite3.Connection, user: str, now_unix_s: float | None = None) -> float:
    """Seconds of reading sessions this user has had since local midnight."""
    now = time.time() if now_unix_s is None else now_unix_s
    midnight = (
        dt.datetime.fromtimestamp(now).replace(hour=0, minute=0, second=0, microsecond=0)
    ).timestamp()
    row = conn.execute(
        "SELECT COALESCE(SUM(MIN(COALESCE(ended_unix_s, last_seen_unix_s), ?)"
        " - MAX(started_unix_s, ?)), 0) FROM sessions WHERE user = ?"
        " AND COALESCE(ended_unix_s, last_seen_unix_s) > ? AND started_unix_s < ?",
        (now, midnight, user, midnight, now),
    ).fetchone()
    return max(0.0, float(row[0]))
