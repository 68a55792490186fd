"""The storage seam of the session log on the device (SQLite): what the sync reads and notes.

The study sync (:mod:`app.study.sync`) never reaches into the writer's tables itself: it asks
this module for each stream's rows after the last sequence the server acknowledged, and notes
the new acknowledgement here. A stream is one device table; a row's per-device sequence is its
id (``INTEGER PRIMARY KEY``) or, for tables without one, its rowid. Rows are only ever added to
these tables (nothing deletes them and the program never runs VACUUM, which could renumber
rowids), so "everything after sequence N" is exactly what the server has not acknowledged yet.

The tables the study adds on the device (its random device id, the enrolments of users as study
participants, the acknowledgements) are component ``study`` of the shared database.
"""

from __future__ import annotations

import sqlite3
import time
import uuid
from dataclasses import dataclass

from profiles.db import migrate, transaction

COMPONENT = "study"

MIGRATIONS: list[str] = [
    """
    CREATE TABLE study_device (
        id INTEGER PRIMARY KEY CHECK (id = 1),
        device_uid TEXT NOT NULL,
        created_unix_s REAL NOT NULL
    );
    CREATE TABLE study_enrolments (
        id INTEGER PRIMARY KEY,
        user TEXT NOT NULL,
        participant_code TEXT NOT NULL,
        t_unix_s REAL NOT NULL
    );
    CREATE TABLE study_sync_acks (
        study_uid TEXT NOT NULL,
        stream TEXT NOT NULL,
        acked_seq INTEGER NOT NULL,
        updated_unix_s REAL NOT NULL,
        PRIMARY KEY (study_uid, stream)
    )
    """,
]

# A session's row changes until it ends (last seen, end, reason) and the device may only add
# rows on the server, so a session is sent once it is final: ended, or not seen for this long
# (cut short by a crash or power loss; the writer marks a live session seen every half second).
SESSION_SETTLE_S = 3600.0


@dataclass(frozen=True)
class Stream:
    """One device table as the server receives it.

    ``columns`` are the device's, ``server_columns`` (same order) the server's with their
    PostgreSQL types; the server's key columns ``device_uid`` and ``seq`` come first.
    """

    name: str
    table: str
    key: str
    columns: tuple[str, ...]
    server_columns: tuple[tuple[str, str], ...]


def _cols(*pairs: str) -> tuple[tuple[str, str], ...]:
    return tuple((p.split()[0], p.split()[1]) for p in pairs)


STREAMS: tuple[Stream, ...] = (
    Stream(
        "sessions", "sessions", "id",
        ("user", "device_id", "mode", "profile_json", "started_unix_s", "last_seen_unix_s",
         "ended_unix_s", "end_reason"),
        _cols("user_name text", "device_label text", "mode text", "profile_json text",
              "started_unix_s float8", "last_seen_unix_s float8", "ended_unix_s float8",
              "end_reason text"),
    ),
    Stream(
        "electrode_samples", "electrode_samples", "rowid",
        ("session_id", "t_unix_s", "electrode", "mean_current_ma", "max_current_ma",
         "voltage_v", "impedance_kohm"),
        _cols("session_seq int8", "t_unix_s float8", "electrode int4", "mean_current_ma float8",
              "max_current_ma float8", "voltage_v float8", "impedance_kohm float8"),
    ),
    Stream(
        "words", "words", "rowid", ("session_id", "t_unix_s", "word", "cells"),
        _cols("session_seq int8", "t_unix_s float8", "word text", "cells text"),
    ),
    Stream(
        "session_events", "session_events", "rowid",
        ("session_id", "t_unix_s", "kind", "code", "detail", "value", "electrode"),
        _cols("session_seq int8", "t_unix_s float8", "kind text", "code text", "detail text",
              "value float8", "electrode int4"),
    ),
    Stream(
        "comfort_ratings", "comfort_ratings", "rowid", ("session_id", "t_unix_s", "rating", "via"),
        _cols("session_seq int8", "t_unix_s float8", "rating int4", "via text"),
    ),
    Stream(
        "adverse_events", "adverse_events", "rowid", ("session_id", "t_unix_s", "kind", "note"),
        _cols("session_seq int8", "t_unix_s float8", "kind text", "note text"),
    ),
    Stream(
        "calibrations", "calibrations", "id",
        ("user", "electrode", "method", "threshold_ma", "comfort_max_ma", "trials_json",
         "t_unix_s"),
        _cols("user_name text", "electrode int4", "method text", "threshold_ma float8",
              "comfort_max_ma float8", "trials_json text", "t_unix_s float8"),
    ),
    Stream(
        "recognition_tests", "recognition_tests", "id",
        ("user", "session_id", "kind", "started_unix_s", "accuracy", "mean_response_s",
         "confusion_json"),
        _cols("user_name text", "session_seq int8", "kind text", "started_unix_s float8",
              "accuracy float8", "mean_response_s float8", "confusion_json text"),
    ),
    Stream(
        "recognition_trials", "recognition_trials", "rowid",
        ("test_id", "t_unix_s", "presented", "answered", "correct", "response_s", "via"),
        _cols("test_seq int8", "t_unix_s float8", "presented text", "answered text",
              "correct int4", "response_s float8", "via text"),
    ),
    Stream(
        "audit_log", "audit_log", "id", ("t_unix_s", "actor", "action", "user", "detail_json"),
        _cols("t_unix_s float8", "actor text", "action text", "user_name text",
              "detail_json text"),
    ),
    Stream(
        "enrolments", "study_enrolments", "id", ("user", "participant_code", "t_unix_s"),
        _cols("user_name text", "participant_code text", "t_unix_s float8"),
    ),
)  # fmt: skip

STREAM_BY_NAME = {s.name: s for s in STREAMS}


class SyncSource:
    """The device's side of a sync: its id, each stream's unsent rows, the acknowledgements."""

    def __init__(self, conn: sqlite3.Connection) -> None:
        self.conn = conn
        migrate(conn, COMPONENT, MIGRATIONS)

    def device_uid(self) -> str:
        """This database's random device id, drawn the first time it is asked for.

        Random, not the host name: two Pis both called ``raspberrypi`` must never share rows'
        keys on the server (the second one's rows would be taken for duplicates).
        """
        row = self.conn.execute("SELECT device_uid FROM study_device WHERE id = 1").fetchone()
        if row is not None:
            return str(row[0])
        with transaction(self.conn):
            self.conn.execute(
                "INSERT INTO study_device (id, device_uid, created_unix_s) VALUES (1, ?, ?)"
                " ON CONFLICT(id) DO NOTHING",
                (uuid.uuid4().hex, time.time()),
            )
        return str(self.conn.execute("SELECT device_uid FROM study_device").fetchone()[0])

    def acked(self, study_uid: str, stream: str) -> int:
        row = self.conn.execute(
            "SELECT acked_seq FROM study_sync_acks WHERE study_uid = ? AND stream = ?",
            (study_uid, stream),
        ).fetchone()
        return int(row[0]) if row else 0

    def ack(self, study_uid: str, stream: str, seq: int) -> None:
        """Note that the server holds every row of ``stream`` up to ``seq`` (never goes back)."""
        with transaction(self.conn):
            self.conn.execute(
                "INSERT INTO study_sync_acks (study_uid, stream, acked_seq, updated_unix_s)"
                " VALUES (?, ?, ?, ?) ON CONFLICT(study_uid, stream) DO UPDATE SET"
                " acked_seq = MAX(acked_seq, excluded.acked_seq),"
                " updated_unix_s = excluded.updated_unix_s",
                (study_uid, stream, seq, time.time()),
            )

    def unsent(self, stream: Stream, after_seq: int, limit: int) -> list[tuple[object, ...]]:
        """Up to ``limit`` rows of ``stream`` after ``after_seq``, each ``(seq, *columns)``.

        Sessions stop at the first one not final yet, so the acknowledged sequence never
        passes a session the server does not have in its final form.
        """
        cur = self.conn.cursor()
        cur.row_factory = None  # plain tuples: they go straight into COPY
        cols = ", ".join(stream.columns)
        rows = cur.execute(
            f"SELECT {stream.key}, {cols} FROM {stream.table} WHERE {stream.key} > ?"
            f" ORDER BY {stream.key} LIMIT ?",
            (after_seq, limit),
        ).fetchall()
        if stream.name == "sessions":
            settled_before = time.time() - SESSION_SETTLE_S
            for n, r in enumerate(rows):
                ended, last_seen = r[7], r[6]
                if ended is None and last_seen > settled_before:
                    return rows[:n]
        return rows

    def counts(self) -> dict[str, int]:
        """Rows per stream on the device (what a complete sync leaves on the server)."""
        return {
            s.name: int(self.conn.execute(f"SELECT COUNT(*) FROM {s.table}").fetchone()[0])
            for s in STREAMS
        }

    def enrol(self, user: str, participant_code: str) -> int:
        """Record that ``user`` on this device is study participant ``participant_code``."""
        with transaction(self.conn):
            cur = self.conn.execute(
                "INSERT INTO study_enrolments (user, participant_code, t_unix_s) VALUES (?, ?, ?)",
                (user, participant_code, time.time()),
            )
        assert cur.lastrowid is not None
        return cur.lastrowid

    def enrolments(self) -> dict[str, str]:
        """Each enrolled user's current participant code (the latest enrolment wins)."""
        out: dict[str, str] = {}
        for r in self.conn.execute(
            "SELECT user, participant_code FROM study_enrolments ORDER BY id"
        ):
            out[r[0]] = r[1]
        return out
