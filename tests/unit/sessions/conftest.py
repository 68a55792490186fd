from __future__ import annotations

import sqlite3
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from app.sessions.schema import open_database


@pytest.fixture
def db_path(tmp_path: Path) -> Path:
    return tmp_path / "data" / "fingereye.sqlite3"


@pytest.fixture
def reader(db_path: Path) -> Callable[[str, tuple[object, ...]], list[tuple[object, ...]]]:
    """Query the database from a connection of its own, as another process would see it."""

    def query(sql: str, params: tuple[object, ...] = ()) -> list[tuple[object, ...]]:
        if not db_path.exists():  # connecting would create it: report "not there yet"
            return []
        conn = sqlite3.connect(db_path)
        try:
            return [tuple(r) for r in conn.execute(sql, params)]
        finally:
            conn.close()

    return query


def wait_for(predicate: Callable[[], bool], timeout_s: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            if predicate():
                return True
        except (IndexError, sqlite3.OperationalError):
            pass  # not written yet
        time.sleep(0.02)
    return predicate()


@pytest.fixture
def conn(db_path: Path) -> sqlite3.Connection:
    c = open_database(db_path)
    yield c  # type: ignore[misc]
    c.close()
