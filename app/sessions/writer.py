"""The session log writer: one thread behind a bounded queue, batched commits in WAL mode.

Nothing that stimulates waits on the disk: ``SessionHandle.record`` puts a small record on a
bounded queue and returns at once (a full queue drops the record and says so later). The writer
thread commits a batch at least every ``flush_interval_s`` (0.5 s by default) and at once for
faults, emergency stops, adverse events, limits and session ends, so a SIGKILL loses at most the
last half second or so. A write that fails (disk full, I/O error, database locked) is rolled
back whole, the records are kept in memory (bounded) and retried, and the program is told with a
typed :mod:`app.sessions.events` log event.
"""

from __future__ import annotations

import errno
import itertools
import logging
import os
import queue
import sqlite3
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from app.sessions import events as ev
from app.sessions.repository.log import write_batch as _write_batch
from app.sessions.schema import open_database

log = logging.getLogger(__name__)

EventCallback = Callable[[ev.LogEvent], None]
_Item = tuple[int, "ev.Record | ev.SessionStart"]
# Frequent records that may be dropped when memory is bounded; the rare ones are always kept.
_DROPPABLE = (ev.ElectrodeSummary, ev.WordPresented)
_ACCEPTED = (
    ev.SessionStart,
    ev.ElectrodeSummary,
    ev.WordPresented,
    ev.Pause,
    ev.ModeChanged,
    ev.IntensityChanged,
    ev.Fault,
    ev.EmergencyStop,
    ev.ComfortRating,
    ev.AdverseEvent,
    ev.LimitNotice,
    ev.SessionEnd,
)


@dataclass
class _Barrier:
    done: threading.Event = field(default_factory=threading.Event)
    ok: bool = False


_STOP = object()
# Errors a record's own content causes (a value SQLite cannot bind, a broken constraint, a
# type the log does not take), as opposed to the disk or the database failing.
_BAD_DATA = (
    sqlite3.InterfaceError,
    sqlite3.IntegrityError,
    sqlite3.ProgrammingError,
    TypeError,
    ValueError,
    OverflowError,
)
_MAX_DRAIN = 5_000


class SessionHandle:
    """One reading session as the program sees it; records go to the log without waiting."""

    def __init__(self, log_: SessionLog, token: int, start: ev.SessionStart) -> None:
        self._log = log_
        self.token = token
        self.start = start
        self.ended = False

    @property
    def session_id(self) -> int | None:
        """The session's id in the database, once its first batch is saved."""
        return self._log._ids.get(self.token)

    def record(self, record: ev.Record) -> bool:
        """Queue a record; False if it was dropped (log too far behind, session over).

        Never raises for the log's state and never waits: it may be called from the
        stimulation path (a late telemetry event after the end is simply not logged).
        """
        if self.ended:
            log.warning("record after the end of a session not logged: %r", record)
            return False
        if isinstance(record, ev.SessionEnd):
            self.ended = True
            # Not on the stimulation path: worth a short wait rather than a session without end.
            return self._log._submit(self.token, record, wait_s=1.0)
        return self._log._submit(self.token, record)

    def end(self, reason: str = "ended") -> None:
        if not self.ended:
            self.record(ev.SessionEnd(reason))


class SessionLog:
    """Crash-safe session log writer over the shared database."""

    def __init__(
        self,
        db_path: str | os.PathLike[str],
        on_event: EventCallback | None = None,
        flush_interval_s: float = 0.5,
        queue_size: int = 20_000,
        max_pending: int = 50_000,
        retry_s: float = 2.0,
        connect: Callable[[Path], sqlite3.Connection] = open_database,
    ) -> None:
        self.db_path = Path(db_path)
        self._on_event = on_event
        self.flush_interval_s = flush_interval_s
        self.max_pending = max_pending
        self.retry_s = retry_s
        self._connect = connect
        self._queue: queue.Queue[object] = queue.Queue(maxsize=queue_size)
        self._tokens = itertools.count(1)
        self._ids: dict[int, int] = {}
        self._live: set[int] = set()
        self._pending: list[_Item] = []
        self._conn: sqlite3.Connection | None = None
        self._failing: str | None = None
        self._next_retry = 0.0
        self._dropped_queue = 0
        self._dropped_memory = 0
        self._reported_dropped = 0
        self._closed = False
        self.written_records = 0
        self._thread = threading.Thread(target=self._run, name="session-log", daemon=True)
        self._thread.start()

    # --- the caller's side (never blocks) ----------------------------------------------------

    def start(self, start: ev.SessionStart) -> SessionHandle:
        token = next(self._tokens)
        handle = SessionHandle(self, token, start)
        # Before reading starts, so it may wait a moment; a start that is lost anyway makes a
        # handle that logs nothing (its records would have no session to belong to).
        if not self._submit(token, start, wait_s=1.0):
            handle.ended = True
        elif not self.flush(timeout_s=2.0):
            # The session row is saved before the first stimulus (a SIGKILL or a power cut
            # right after the first word must not leave a felt word with no session); a disk
            # that fails now is reported by the writer and the records wait in memory.
            log.warning("session start not yet on disk; reading goes on")
        return handle

    def _submit(self, token: int, record: ev.Record | ev.SessionStart, wait_s: float = 0.0) -> bool:
        if self._closed:
            log.warning("record after the session log closed not logged: %r", record)
            return False
        if not isinstance(record, _ACCEPTED):
            raise TypeError(f"the session log does not take {type(record).__name__}")
        try:
            if wait_s > 0:
                self._queue.put((token, record), timeout=wait_s)
            else:
                self._queue.put_nowait((token, record))
        except queue.Full:
            self._dropped_queue += 1
            return False
        return True

    def flush(self, timeout_s: float = 5.0) -> bool:
        """Wait until everything queued so far is saved; False if it could not be (yet)."""
        barrier = _Barrier()
        try:
            self._queue.put(barrier, timeout=timeout_s)
        except queue.Full:
            return False
        return barrier.done.wait(timeout_s) and barrier.ok

    def close(self, timeout_s: float = 5.0) -> bool:
        """Save what is queued and stop the writer; False if records could not be saved."""
        if self._closed:
            return not self._pending
        self._closed = True
        try:
            self._queue.put(_STOP, timeout=timeout_s)
        except queue.Full:
            log.error("session log queue still full at close; records may be lost")
        self._thread.join(timeout_s)
        return not self._pending and not self._thread.is_alive()

    @property
    def failing(self) -> str | None:
        """ "disk_full", "write_failed" or None when saving works."""
        return self._failing

    # --- the writer thread ---------------------------------------------------------------------

    def _run(self) -> None:
        while True:
            try:
                self._loop()
                return
            except Exception as exc:  # the log thread must outlive any bug in a batch
                log.exception("session log writer failed; going on")
                self._failed(exc)

    def _loop(self) -> None:
        next_flush = time.monotonic() + self.flush_interval_s
        while True:
            try:
                item = self._queue.get(timeout=max(0.0, next_flush - time.monotonic()))
            except queue.Empty:
                item = None
            urgent = False
            # Drain what has piled up so one commit carries it all (bounded, so a flood of
            # records cannot postpone the commit).
            drained = 0
            while item is not None:
                if item is _STOP:
                    self._flush(force=True)
                    self._report_drops()
                    self._close_conn()
                    return
                if isinstance(item, _Barrier):
                    item.ok = self._flush(force=True)
                    item.done.set()
                else:
                    urgent |= self._accept(item)  # type: ignore[arg-type]
                drained += 1
                if drained >= _MAX_DRAIN or time.monotonic() >= next_flush:
                    break
                try:
                    item = self._queue.get_nowait()
                except queue.Empty:
                    item = None
            now = time.monotonic()
            if urgent or now >= next_flush:
                self._flush()
                self._report_drops()
                next_flush = now + self.flush_interval_s

    def _accept(self, item: _Item) -> bool:
        token, record = item
        if isinstance(record, _DROPPABLE) and len(self._pending) >= self.max_pending:
            self._dropped_memory += 1
            return False
        self._pending.append(item)
        if isinstance(record, ev.SessionStart):
            self._live.add(token)
        elif isinstance(record, ev.SessionEnd):
            self._live.discard(token)
        return isinstance(record, ev.URGENT_RECORDS)

    def _flush(self, force: bool = False) -> bool:
        if self._failing and not force and time.monotonic() < self._next_retry:
            return False
        if not self._pending and not self._live:
            return True
        batch = self._pending
        try:
            conn = self._connection()
            new_ids = _write_batch(conn, batch, self._ids, self._live_ids())
        except _BAD_DATA as exc:
            # One malformed record must not stop the log: save the rest one by one.
            log.error("session log batch refused (%s); saving record by record", exc)
            return self._salvage()
        except (sqlite3.Error, OSError) as exc:  # OSError: the folder or file cannot be made
            self._failed(exc)
            return False
        self._ids.update(new_ids)
        self._pending = []
        self.written_records += len(batch)
        if self._failing:
            self._failing = None
            self._emit(ev.LogRecovered(time.time(), "Session log: saving works again.", len(batch)))
        return True

    def _salvage(self) -> bool:
        conn = self._connection()
        kept: list[_Item] = []
        for n, item in enumerate(self._pending):
            try:
                self._ids.update(_write_batch(conn, [item], self._ids, []))
                self.written_records += 1
            except _BAD_DATA:
                log.error("session log dropped a malformed record: %r", item[1])
                self._dropped_memory += 1
            except sqlite3.Error as exc:
                kept = self._pending[n:]
                self._pending = kept
                self._failed(exc)
                return False
        self._pending = []
        return True

    def _live_ids(self) -> list[int]:
        return [self._ids[t] for t in self._live if t in self._ids]

    def _connection(self) -> sqlite3.Connection:
        if self._conn is None:
            self._conn = self._connect(self.db_path)
        return self._conn

    def _close_conn(self) -> None:
        if self._conn is not None:
            try:
                self._conn.close()
            except sqlite3.Error:
                log.exception("closing the session log")
            self._conn = None

    def _failed(self, exc: Exception) -> None:
        full = (
            getattr(exc, "sqlite_errorcode", None) == sqlite3.SQLITE_FULL
            or getattr(exc, "errno", None) == errno.ENOSPC
            or (isinstance(exc, sqlite3.Error) and "full" in str(exc))
        )
        kind = "disk_full" if full else "write_failed"
        self._next_retry = time.monotonic() + self.retry_s
        if not isinstance(exc, sqlite3.OperationalError):
            self._close_conn()  # reopen on retry: the connection itself may be what broke
        if self._failing == kind:
            return
        self._failing = kind
        log.error("session log cannot save %d records: %s", len(self._pending), exc)
        n = len(self._pending)
        if full:
            self._emit(
                ev.LogDiskFull(
                    time.time(),
                    "Disk full: the session log cannot save; reading goes on, records are "
                    "kept in memory for now.",
                    n,
                )
            )
        else:
            self._emit(ev.LogWriteFailed(time.time(), f"The session log cannot save: {exc}.", n))

    def _report_drops(self) -> None:
        dropped = self._dropped_queue + self._dropped_memory
        if dropped > self._reported_dropped:
            count = dropped - self._reported_dropped
            self._reported_dropped = dropped
            log.error("session log dropped %d records", count)
            self._emit(
                ev.LogRecordsDropped(time.time(), f"The session log lost {count} records.", count)
            )

    def _emit(self, event: ev.LogEvent) -> None:
        if self._on_event is None:
            return
        try:
            self._on_event(event)
        except Exception:  # a broken listener must not stop the log
            log.exception("session log listener failed on %s", type(event).__name__)
