"""The one embedded SQLite database (profiles and session logs share it).

WAL journal so a crash loses at most the last uncommitted transaction, file mode 0600, and
per-component schema versions so each part of the program migrates its own tables.

``synchronous=FULL``: the WAL is synced at every commit, so a commit that returned survives a
power cut too (with NORMAL a power cut could lose every commit since the last checkpoint). The
session log commits about twice a second from its own thread; FULL measured 8-16 ms a commit
(median, a loaded shared disk) against 0.3 ms, and +0.06 points of one core
(benchmarks/sessions_sync.py, docs/clinician.md).
"""

from __future__ import annotations

import contextlib
import os
import sqlite3
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

Migration = str | Callable[[sqlite3.Connection], None]


def connect(path: str | os.PathLike[str], timeout_s: float = 5.0) -> sqlite3.Connection:
    """Open (creating with mode 0600) the database in WAL mode with foreign keys on."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
    if not p.exists():
        fd = os.open(p, os.O_CREAT | os.O_WRONLY, 0o600)
        os.close(fd)
    os.chmod(p, 0o600)
    conn = sqlite3.connect(p, timeout=timeout_s, isolation_level=None, check_same_thread=False)
    conn.row_factory = sqlite3.Row
    conn.execute("PRAGMA journal_mode=WAL")
    conn.execute("PRAGMA synchronous=FULL")  # a power cut keeps every commit that returned
    conn.execute("PRAGMA foreign_keys=ON")
    conn.execute(
        "CREATE TABLE IF NOT EXISTS schema_version ("
        " component TEXT PRIMARY KEY, version INTEGER NOT NULL)"
    )
    return conn


@contextlib.contextmanager
def transaction(conn: sqlite3.Connection) -> Iterator[sqlite3.Connection]:
    """An atomic change: all of it lands, or none of it."""
    conn.execute("BEGIN IMMEDIATE")
    try:
        yield conn
    except BaseException:
        conn.execute("ROLLBACK")
        raise
    conn.execute("COMMIT")


def schema_version(conn: sqlite3.Connection, component: str) -> int:
    row = conn.execute(
        "SELECT version FROM schema_version WHERE component = ?", (component,)
    ).fetchone()
    return int(row[0]) if row else 0


def migrate(conn: sqlite3.Connection, component: str, migrations: Sequence[Migration]) -> int:
    """Apply a component's migrations that have not run yet; each one atomically.

    ``migrations[i]`` brings the schema from version i to i+1 (SQL script or a function).
    Returns the version reached.
    """
    current = schema_version(conn, component)
    if current > len(migrations):
        raise RuntimeError(
            f"database {component} schema is version {current}, newer than this program knows"
        )
    for version in range(current, len(migrations)):
        step = migrations[version]
        with transaction(conn):
            if isinstance(step, str):
                for statement in _statements(step):
                    conn.execute(statement)
            else:
                step(conn)
            conn.execute(
                "INSERT INTO schema_version(component, version) VALUES (?, ?) "
                "ON CONFLICT(component) DO UPDATE SET version = excluded.version",
                (component, version + 1),
            )
    return len(migrations)


def _statements(script: str) -> list[str]:
    return [s.strip() for s in script.split(";") if s.strip()]
