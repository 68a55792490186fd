"""A real PostgreSQL for the study tests: one throw-away server per test run, a database each.

Skipped, with the reason, where Debian's `postgresql` package is not installed.
"""

from __future__ import annotations

import itertools
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from app.sessions import events as ev
from app.sessions.writer import SessionLog
from tests.pg_server import PgServer, find_bin_dir, throwaway_server

PIN = "739146"
_names = itertools.count(1)


@pytest.fixture(scope="session")
def pg() -> Iterator[PgServer]:
    if find_bin_dir() is None:
        pytest.skip("PostgreSQL is not installed (Debian package `postgresql`): no study tests")
    with throwaway_server() as server:
        yield server


@dataclass
class Study:
    server: PgServer
    dbname: str
    owner_dsn: Path
    device_dsn: Path
    clinician_dsn: Path

    def sql(self, statement: str) -> list[tuple[object, ...]]:
        return self.server.sql(statement, self.dbname)

    def count(self, table: str) -> int:
        return int(self.sql(f"SELECT count(*) FROM {table}")[0][0])  # type: ignore[call-overload]


def write_dsn(path: Path, dsn: str) -> Path:
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "w") as f:
        f.write(dsn + "\n")
    return path


@pytest.fixture
def study(pg: PgServer, tmp_path: Path) -> Study:
    """A new study database, its schema made by `fingereye study init`, and its roles."""
    name = f"study{next(_names)}_{os.getpid()}"
    pg.create_database(name)
    owner = write_dsn(tmp_path / "owner.dsn", pg.dsn(name))
    r = fe_cli("study", "init", "--to-file", str(owner), "--json", home=tmp_path / "owner-home")
    assert r.returncode == 0, r.stderr
    # The documented step (docs/study.md): one login role per device, one per clinician.
    pg.sql(
        f"DO $$ BEGIN IF NOT EXISTS (SELECT 1 FROM pg_roles WHERE rolname = 'glove_{name}')"
        f" THEN CREATE ROLE glove_{name} LOGIN IN ROLE fingereye_device;"
        f" CREATE ROLE doctor_{name} LOGIN IN ROLE fingereye_clinician; END IF; END $$",
        name,
    )
    device = write_dsn(tmp_path / "device.dsn", pg.dsn(name, f"glove_{name}"))
    clinician = write_dsn(tmp_path / "clinician.dsn", pg.dsn(name, f"doctor_{name}"))
    return Study(pg, name, owner, device, clinician)


@pytest.fixture
def pg_empty(pg: PgServer, tmp_path: Path) -> Path:
    """A DSN file of a database without the study schema."""
    name = f"empty{next(_names)}_{os.getpid()}"
    pg.create_database(name)
    return write_dsn(tmp_path / "empty.dsn", pg.dsn(name))


def fe_cli(
    *args: str, home: Path, stdin: str = "", env: dict[str, str] | None = None, timeout: float = 120
) -> subprocess.CompletedProcess[str]:
    """`fingereye ARGS` as a user runs it, with its own home."""
    return subprocess.run(
        [sys.executable, "-m", "app", "--home", str(home), *args],
        input=stdin,
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, "FINGEREYE_HOME": str(home), **(env or {})},
    )


def sync_cli(home: Path, dsn_file: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    return fe_cli(
        "sessions", "sync", "--to-file", str(dsn_file), "--pin-stdin", *extra,
        home=home, stdin=PIN + "\n",
    )  # fmt: skip


def make_device(
    home: Path,
    users: tuple[str, ...] = ("ana",),
    sessions: int = 2,
    seconds: int = 60,
    electrodes: int = 6,
    t0: float | None = None,
    pin: bool = True,
) -> Path:
    """A device's home with real sessions written by the real session log; returns the home."""
    db = home / "data" / "fingereye.sqlite3"
    log = SessionLog(db)
    start = time.time() - 86400 * 8 if t0 is None else t0
    for n in range(sessions):
        for u, user in enumerate(users):
            t = start + n * 86400 + u * 7200
            s = log.start(ev.SessionStart(user, "glove", {"intensity_ma": 2.0}, "both", t))
            for sec in range(seconds):
                for e in range(1, electrodes + 1):
                    s.record(ev.ElectrodeSummary(e, 1.0 + 0.1 * e, 1.9, 70.0, 40.0 + e,
                                                 t_unix_s=t + sec))  # fmt: skip
                if sec % 2 == 0:
                    s.record(ev.WordPresented(f"w{sec}", (1, 3), t_unix_s=t + sec + 0.5))
                if sec % 500 == 499:
                    assert log.flush(30)
            s.record(ev.ComfortRating(4, t_unix_s=t + 10))
            s.record(ev.Fault("E_IMPEDANCE", "dot 3 lifted", 3, t_unix_s=t + 20))
            s.record(ev.LimitNotice("session", 60.0, False, t_unix_s=t + 30))
            s.record(ev.AdverseEvent("tingling", "mild", t_unix_s=t + 40))
            s.record(ev.SessionEnd("ended", t_unix_s=t + seconds))
            assert log.flush(30)
    assert log.close()
    if pin:
        r = fe_cli("sessions", "pin", "--pin-stdin", home=home, stdin=PIN + "\n")
        assert r.returncode == 0, r.stderr
    return home
