from __future__ import annotations

import sqlite3
import stat
from pathlib import Path

import pytest

from profiles.db import connect, migrate, schema_version, transaction


def test_database_is_private_and_in_wal_mode(tmp_path: Path) -> None:
    path = tmp_path / "sub" / "fe.sqlite3"
    conn = connect(path)
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_migrations_run_once_per_component(tmp_path: Path) -> None:
    path = tmp_path / "fe.sqlite3"
    steps = ["CREATE TABLE a (x INTEGER)", "ALTER TABLE a ADD COLUMN y TEXT"]
    conn = connect(path)
    assert migrate(conn, "demo", steps) == 2
    assert migrate(conn, "demo", steps) == 2  # nothing to do the second time
    conn.execute("INSERT INTO a (x, y) VALUES (1, 'one')")
    assert schema_version(conn, "demo") == 2
    assert schema_version(conn, "other") == 0
    conn.close()
    again = connect(path)
    assert again.execute("SELECT y FROM a").fetchone()[0] == "one"


def test_failed_migration_leaves_the_old_version(tmp_path: Path) -> None:
    conn = connect(tmp_path / "fe.sqlite3")
    migrate(conn, "demo", ["CREATE TABLE a (x INTEGER)"])
    with pytest.raises(sqlite3.OperationalError):
        migrate(conn, "demo", ["CREATE TABLE a (x INTEGER)", "CREATE TABLE b (; broken"])
    assert schema_version(conn, "demo") == 1


def test_transaction_rolls_back_on_error(tmp_path: Path) -> None:
    conn = connect(tmp_path / "fe.sqlite3")
    conn.execute("CREATE TABLE t (x INTEGER)")
    with pytest.raises(ValueError), transaction(conn):
        conn.execute("INSERT INTO t VALUES (1)")
        raise ValueError("boom")
    assert conn.execute("SELECT COUNT(*) FROM t").fetchone()[0] == 0
