"""The clinician's tables (SQLite): the PIN, the audit trail, limits, calibrations, tests.

Callers own the transactions (``profiles.db.transaction``) so a change and its audit row land
together; these functions only run the statements.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Sequence
from typing import Any

# --- the clinician PIN -------------------------------------------------------------------------


def has_pin(conn: sqlite3.Connection) -> bool:
    return conn.execute("SELECT 1 FROM clinician_pin WHERE id = 1").fetchone() is not None


def pin_row(conn: sqlite3.Connection) -> tuple[Any, ...] | None:
    """(hash, salt, n, r, p, failed_attempts, locked_until_unix_s, pepper_id), or None without
    a PIN."""
    row = conn.execute(
        "SELECT hash, salt, n, r, p, failed_attempts, locked_until_unix_s, pepper_id"
        " FROM clinician_pin WHERE id = 1"
    ).fetchone()
    return None if row is None else tuple(row)


def failed_attempts(conn: sqlite3.Connection) -> int:
    row = conn.execute("SELECT failed_attempts FROM clinician_pin WHERE id = 1").fetchone()
    return 0 if row is None else int(row[0])


def store_pin(
    conn: sqlite3.Connection,
    digest: bytes,
    salt: bytes,
    n: int,
    r: int,
    p: int,
    pepper_id: str | None = None,
) -> None:
    """Set the PIN's hash (and which device key peppers it); a new PIN also clears the failed
    attempts and any lockout."""
    conn.execute(
        "INSERT INTO clinician_pin (id, hash, salt, n, r, p, pepper_id)"
        " VALUES (1, ?, ?, ?, ?, ?, ?)"
        " ON CONFLICT(id) DO UPDATE SET hash = excluded.hash, salt = excluded.salt,"
        " n = excluded.n, r = excluded.r, p = excluded.p, failed_attempts = 0,"
        " locked_until_unix_s = 0, pepper_id = excluded.pepper_id",
        (digest, salt, n, r, p, pepper_id),
    )


def set_attempts(conn: sqlite3.Connection, failed: int, locked_until_unix_s: float) -> None:
    conn.execute(
        "UPDATE clinician_pin SET failed_attempts = ?, locked_until_unix_s = ?",
        (failed, locked_until_unix_s),
    )


# --- the audit trail -------------------------------------------------------------------------


def add_audit(
    conn: sqlite3.Connection,
    t_unix_s: float,
    actor: str,
    action: str,
    user: str | None,
    detail_json: str,
) -> None:
    conn.execute(
        "INSERT INTO audit_log (t_unix_s, actor, action, user, detail_json) VALUES (?, ?, ?, ?, ?)",
        (t_unix_s, actor, action, user, detail_json),
    )


def audit_rows(conn: sqlite3.Connection, user: str | None = None) -> list[tuple[Any, ...]]:
    """(t_unix_s, actor, action, user, detail_json), oldest first."""
    sql = "SELECT t_unix_s, actor, action, user, detail_json FROM audit_log"
    params: tuple[object, ...] = ()
    if user is not None:
        sql += " WHERE user = ?"
        params = (user,)
    return [tuple(r) for r in conn.execute(sql + " ORDER BY id", params)]


# --- adverse events found after a session ----------------------------------------------------


def add_adverse_event(
    conn: sqlite3.Connection, session_id: int, t_unix_s: float, kind: str, note: str
) -> None:
    conn.execute(
        "INSERT INTO adverse_events VALUES (?, ?, ?, ?)", (session_id, t_unix_s, kind, note)
    )


# --- prolonged-use limits --------------------------------------------------------------------


def limits_row(conn: sqlite3.Connection, user: str) -> tuple[Any, ...] | None:
    """(max_session_s, daily_total_s, warn_before_s JSON), or None when none are set."""
    row = conn.execute(
        "SELECT max_session_s, daily_total_s, warn_before_s FROM usage_limits WHERE user = ?",
        (user,),
    ).fetchone()
    return None if row is None else tuple(row)


def store_limits(
    conn: sqlite3.Connection,
    user: str,
    max_session_s: float | None,
    daily_total_s: float | None,
    warn_before_json: str,
    t_unix_s: float,
) -> None:
    conn.execute(
        "INSERT INTO usage_limits (user, max_session_s, daily_total_s, warn_before_s,"
        " updated_unix_s) VALUES (?, ?, ?, ?, ?) ON CONFLICT(user) DO UPDATE SET"
        " max_session_s = excluded.max_session_s, daily_total_s = excluded.daily_total_s,"
        " warn_before_s = excluded.warn_before_s, updated_unix_s = excluded.updated_unix_s",
        (user, max_session_s, daily_total_s, warn_before_json, t_unix_s),
    )


# --- calibrations ----------------------------------------------------------------------------


def add_calibration(
    conn: sqlite3.Connection,
    user: str,
    electrode: int | None,
    method: str,
    threshold_ma: float,
    comfort_max_ma: float,
    trials_json: str,
    t_unix_s: float,
) -> int:
    cur = conn.execute(
        "INSERT INTO calibrations (user, electrode, method, threshold_ma, comfort_max_ma,"
        " trials_json, t_unix_s) VALUES (?, ?, ?, ?, ?, ?, ?)",
        (user, electrode, method, threshold_ma, comfort_max_ma, trials_json, t_unix_s),
    )
    assert cur.lastrowid is not None
    return cur.lastrowid


def calibration_rows(conn: sqlite3.Connection, user: str) -> list[tuple[Any, ...]]:
    """(electrode, threshold_ma, comfort_max_ma) of a user's calibrations, oldest first."""
    return [
        tuple(r)
        for r in conn.execute(
            "SELECT electrode, threshold_ma, comfort_max_ma FROM calibrations WHERE user = ?"
            " ORDER BY t_unix_s, id",
            (user,),
        )
    ]


# --- braille-recognition tests ---------------------------------------------------------------


def add_recognition_test(
    conn: sqlite3.Connection,
    user: str,
    session_id: int | None,
    kind: str,
    started_unix_s: float,
    accuracy: float,
    mean_response_s: float | None,
    confusion_json: str,
    trials: Sequence[tuple[float, str, str, int, float | None, str]],
) -> int:
    """A test and its trials (t_unix_s, presented, answered, correct, response_s, via)."""
    cur = conn.execute(
        "INSERT INTO recognition_tests (user, session_id, kind, started_unix_s, accuracy,"
        " mean_response_s, confusion_json) VALUES (?, ?, ?, ?, ?, ?, ?)",
        (user, session_id, kind, started_unix_s, accuracy, mean_response_s, confusion_json),
    )
    test_id = cur.lastrowid
    assert test_id is not None
    conn.executemany(
        "INSERT INTO recognition_trials VALUES (?, ?, ?, ?, ?, ?, ?)",
        [(test_id, *t) for t in trials],
    )
    return test_id


def recognition_rows(conn: sqlite3.Connection, user: str) -> list[tuple[Any, ...]]:
    """(id, session_id, kind, started_unix_s, accuracy, mean_response_s, confusion_json)."""
    return [
        tuple(r)
        for r in conn.execute(
            "SELECT id, session_id, kind, started_unix_s, accuracy, mean_response_s,"
            " confusion_json FROM recognition_tests WHERE user = ? ORDER BY started_unix_s, id",
            (user,),
        )
    ]
