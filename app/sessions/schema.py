"""The session log's tables in the shared database, migrated as component "sessions"."""

from __future__ import annotations

import os
import sqlite3
from pathlib import Path

from profiles.db import connect, migrate

COMPONENT = "sessions"

MIGRATIONS: list[str] = [
    """
    CREATE TABLE sessions (
        id INTEGER PRIMARY KEY,
        user TEXT NOT NULL,
        device_id TEXT NOT NULL,
        mode TEXT NOT NULL,
        profile_json TEXT NOT NULL,
        started_unix_s REAL NOT NULL,
        last_seen_unix_s REAL NOT NULL,
        ended_unix_s REAL,
        end_reason TEXT
    );
    CREATE INDEX sessions_user ON sessions(user, started_unix_s);
    CREATE TABLE electrode_samples (
        session_id INTEGER NOT NULL REFERENCES sessions(id),
        t_unix_s REAL NOT NULL,
        electrode INTEGER NOT NULL,
        mean_current_ma REAL NOT NULL,
        max_current_ma REAL NOT NULL,
        voltage_v REAL NOT NULL,
        impedance_kohm REAL NOT NULL
    );
    CREATE INDEX electrode_samples_session ON electrode_samples(session_id, t_unix_s);
    CREATE TABLE words (
        session_id INTEGER NOT NULL REFERENCES sessions(id),
        t_unix_s REAL NOT NULL,
        word TEXT NOT NULL,
        cells TEXT NOT NULL
    );
    CREATE INDEX words_session ON words(session_id, t_unix_s);
    CREATE TABLE session_events (
        session_id INTEGER NOT NULL REFERENCES sessions(id),
        t_unix_s REAL NOT NULL,
        kind TEXT NOT NULL,
        code TEXT NOT NULL DEFAULT '',
        detail TEXT NOT NULL DEFAULT '',
        value REAL,
        electrode INTEGER
    );
    CREATE INDEX session_events_session ON session_events(session_id, kind, t_unix_s);
    CREATE TABLE comfort_ratings (
        session_id INTEGER NOT NULL REFERENCES sessions(id),
        t_unix_s REAL NOT NULL,
        rating INTEGER NOT NULL CHECK (rating BETWEEN 1 AND 5),
        via TEXT NOT NULL
    );
    CREATE TABLE adverse_events (
        session_id INTEGER NOT NULL REFERENCES sessions(id),
        t_unix_s REAL NOT NULL,
        kind TEXT NOT NULL CHECK (kind IN ('pain', 'tingling', 'redness', 'other')),
        note TEXT NOT NULL
    );
    CREATE TABLE usage_limits (
        user TEXT PRIMARY KEY,
        max_session_s REAL,
        daily_total_s REAL,
        warn_before_s TEXT NOT NULL,
        updated_unix_s REAL NOT NULL
    );
    CREATE TABLE clinician_pin (
        id INTEGER PRIMARY KEY CHECK (id = 1),
        hash BLOB NOT NULL,
        salt BLOB NOT NULL,
        n INTEGER NOT NULL,
        r INTEGER NOT NULL,
        p INTEGER NOT NULL,
        failed_attempts INTEGER NOT NULL DEFAULT 0,
        locked_until_unix_s REAL NOT NULL DEFAULT 0
    );
    CREATE TABLE audit_log (
        id INTEGER PRIMARY KEY,
        t_unix_s REAL NOT NULL,
        actor TEXT NOT NULL,
        action TEXT NOT NULL,
        user TEXT,
        detail_json TEXT NOT NULL
    );
    CREATE TABLE calibrations (
        id INTEGER PRIMARY KEY,
        user TEXT NOT NULL,
        electrode INTEGER,
        method TEXT NOT NULL,
        threshold_ma REAL NOT NULL,
        comfort_max_ma REAL NOT NULL,
        trials_json TEXT NOT NULL,
        t_unix_s REAL NOT NULL
    );
    CREATE INDEX calibrations_user ON calibrations(user, t_unix_s);
    CREATE TABLE recognition_tests (
        id INTEGER PRIMARY KEY,
        user TEXT NOT NULL,
        session_id INTEGER REFERENCES sessions(id),
        kind TEXT NOT NULL,
        started_unix_s REAL NOT NULL,
        accuracy REAL NOT NULL,
        mean_response_s REAL,
        confusion_json TEXT NOT NULL
    );
    CREATE TABLE recognition_trials (
        test_id INTEGER NOT NULL REFERENCES recognition_tests(id),
        t_unix_s REAL NOT NULL,
        presented TEXT NOT NULL,
        answered TEXT NOT NULL,
        correct INTEGER NOT NULL,
        response_s REAL,
        via TEXT NOT NULL
    )
    """,
    # The clinician PIN's hash is peppered with the device-held key (NULL: an older, unpeppered
    # hash, re-hashed with the key at its next correct entry).
    """
    ALTER TABLE clinician_pin ADD COLUMN pepper_id TEXT
    """,
]


def open_database(path: str | os.PathLike[str]) -> sqlite3.Connection:
    """Open the shared database (WAL, 0600) with the session tables migrated."""
    conn = connect(Path(path))
    migrate(conn, COMPONENT, MIGRATIONS)
    return conn
