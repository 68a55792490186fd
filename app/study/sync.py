"""Pushing a device's session log to the study server, in batches, resumable, idempotent.

For each stream (:data:`app.sessions.repository.sync.STREAMS`) the device sends the rows after
the sequence the server last acknowledged, a batch at a time. A batch is one server transaction:
COPY (binary) into the table, or, when some of its rows are there already, into a temporary
table and then ``INSERT … SELECT … ON CONFLICT DO NOTHING`` (the only unique key is
(device_uid, seq)). Only after the batch's COMMIT does the device note the new
acknowledgement. So a SIGKILL or a lost network at any moment leaves either the batch on the
server and not acknowledged (sent again next time; the server keeps the copy it has) or
neither: nothing lost, nothing twice.
Two syncs of one device at once send the same rows; the key keeps one.
"""

from __future__ import annotations

import logging
import sqlite3
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from app.sessions.repository.sync import STREAMS, Stream, SyncSource
from app.study.dsn import describe
from app.study.errors import StudyError, StudySchemaError, StudyServerUnreachable
from app.study.server import _first_line, check_schema, connect

log = logging.getLogger(__name__)

DEFAULT_BATCH_ROWS = 20_000
Rows = list[tuple[object, ...]]


@dataclass
class SyncResult:
    device_uid: str
    study_uid: str
    sent: dict[str, int] = field(default_factory=dict)
    new_on_server: dict[str, int] = field(default_factory=dict)
    batches: int = 0
    seconds: float = 0.0

    @property
    def rows_sent(self) -> int:
        return sum(self.sent.values())

    def as_json(self) -> dict[str, Any]:
        return {
            "device_uid": self.device_uid,
            "study_uid": self.study_uid,
            "rows_sent": self.rows_sent,
            "rows_new_on_server": sum(self.new_on_server.values()),
            "sent": self.sent,
            "new_on_server": self.new_on_server,
            "batches": self.batches,
            "seconds": round(self.seconds, 3),
        }


def _temp_name(stream: Stream) -> str:
    return f"incoming_{stream.name}"


def _server_cols(stream: Stream) -> list[str]:
    return ["device_uid", "seq", *(c for c, _ in stream.server_columns)]


def _prepare(pg: Any) -> None:
    """One temporary table per stream for this connection, emptied at every commit."""
    with pg.transaction():
        for s in STREAMS:
            cols = ", ".join(f"{c} {t}" for c, t in s.server_columns)
            pg.execute(
                f"CREATE TEMP TABLE IF NOT EXISTS {_temp_name(s)}"
                f" (device_uid text, seq int8, {cols}) ON COMMIT DELETE ROWS"
            )


def _types(stream: Stream) -> list[str]:
    return ["text", "int8", *(t for _, t in stream.server_columns)]


def _copy(cur: Any, table: str, stream: Stream, device_uid: str, rows: Rows) -> None:
    cols = ", ".join(_server_cols(stream))
    with cur.copy(f"COPY {table} ({cols}) FROM STDIN (FORMAT BINARY)") as copy:
        copy.set_types(_types(stream))
        for r in rows:
            copy.write_row((device_uid, *r))


def push_batch(pg: Any, stream: Stream, device_uid: str, rows: Rows) -> int:
    """Send one batch in one transaction; returns how many rows were new to the server.

    Straight COPY into the table first (the common case, and several times faster); when a
    row is there already (a batch sent again after a crash, or another sync of this device at
    the same moment) COPY refuses the whole batch, which then goes through a temporary table
    and ``INSERT … ON CONFLICT DO NOTHING``.
    """
    import psycopg

    try:
        with pg.transaction(), pg.cursor() as cur:
            _copy(cur, stream.name, stream, device_uid, rows)
            return len(rows)
    except psycopg.errors.UniqueViolation:
        pass  # rolled back whole; nothing of this batch was kept
    cols = ", ".join(_server_cols(stream))
    with pg.transaction(), pg.cursor() as cur:
        _copy(cur, _temp_name(stream), stream, device_uid, rows)
        cur.execute(
            f"INSERT INTO {stream.name} ({cols}) SELECT {cols} FROM {_temp_name(stream)}"
            " ON CONFLICT DO NOTHING"  # a target would need SELECT, which devices lack
        )
        return int(cur.rowcount)


def sync(
    conn: sqlite3.Connection,
    dsn: str,
    batch_rows: int = DEFAULT_BATCH_ROWS,
    on_batch: Callable[[str, int, int], None] | None = None,
) -> SyncResult:
    """Push everything the study server has not acknowledged yet.

    Args:
        conn: the device's session database.
        dsn: the study server (from :func:`app.study.dsn.read_dsn`).
        batch_rows: rows per server transaction.
        on_batch: called after each acknowledged batch with (stream, rows, acked sequence).
    """
    import psycopg

    started = time.monotonic()
    source = SyncSource(conn)
    device_uid = source.device_uid()
    with connect(dsn, then="nothing was lost, run the sync again later") as pg:
        try:
            study_uid = check_schema(pg)
            result = SyncResult(device_uid, study_uid)
            _prepare(pg)
            for stream in STREAMS:
                acked = source.acked(study_uid, stream.name)
                while rows := source.unsent(stream, acked, batch_rows):
                    new = push_batch(pg, stream, device_uid, rows)
                    acked = int(rows[-1][0])  # type: ignore[call-overload]
                    source.ack(study_uid, stream.name, acked)
                    result.sent[stream.name] = result.sent.get(stream.name, 0) + len(rows)
                    result.new_on_server[stream.name] = (
                        result.new_on_server.get(stream.name, 0) + new
                    )
                    result.batches += 1
                    if on_batch is not None:
                        on_batch(stream.name, len(rows), acked)
                    if len(rows) < batch_rows:
                        break
        except psycopg.OperationalError as exc:
            # The connection broke mid-sync: what was acknowledged stays so, the rest waits.
            raise StudyServerUnreachable(
                f"lost the study server ({describe(dsn)}) during the sync: {_first_line(exc)}"
                "; nothing was lost, run the sync again later"
            ) from exc
        except psycopg.errors.InsufficientPrivilege as exc:
            raise StudySchemaError(
                f"the study server refused this role: {_first_line(exc)}"
            ) from exc
        except psycopg.Error as exc:
            raise StudyError(f"the study server refused the sync: {_first_line(exc)}") from exc
    result.seconds = time.monotonic() - started
    return result
