"""Power loss, not only SIGKILL: the database files as a crash leaves them, mid-write, reopen.

A writer logs a session fast (a word every 5 ms, commits every half second and at once for
urgent records). At random moments it is frozen (SIGSTOP), its database, -wal and -shm files are
copied as they are at that instant, and it goes on. Each copy is then reopened three ways: as it
was; with the WAL cut at a random byte (what a power cut does to writes the disk had not yet
made durable: with synchronous=NORMAL the WAL's tail is not synced at each commit); and without
its -shm (rebuilt on open). Every reopened copy must pass SQLite's integrity check and hold a
prefix of the words, with no holes. (The program runs with synchronous=FULL, so a real power cut
keeps every commit that returned; the cut WAL is the worse case of NORMAL, and still whole.)
"""

from __future__ import annotations

import contextlib
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from app.sessions.schema import open_database

ROOT = Path(__file__).resolve().parents[3]
SNAPSHOTS = 24
SUFFIXES = ("", "-wal", "-shm")


def _snapshot(db: Path, into: Path) -> None:
    into.mkdir()
    for suffix in SUFFIXES:
        src = Path(f"{db}{suffix}")
        # A file not there is not created yet (before the first write) or checkpointed away.
        with contextlib.suppress(FileNotFoundError):
            shutil.copyfile(src, into / f"fe.sqlite3{suffix}")


def _words(folder: Path) -> list[int]:
    """Reopen a copy as the program would and read the session's words (asserting it is whole)."""
    db = folder / "fe.sqlite3"
    if not db.exists():
        return []
    conn = open_database(db)  # migrations and all: the next start of the program
    try:
        assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok", folder.name
        rows = conn.execute(
            "SELECT word FROM words w JOIN sessions s ON s.id = w.session_id WHERE s.user = ?",
            ("crash-power",),
        ).fetchall()
    finally:
        conn.close()
    return sorted(int(r[0].split(":")[1]) for r in rows)


def _variant(snap: Path, name: str, rng: random.Random) -> Path:
    out = snap.parent / f"{snap.name}-{name}"
    shutil.copytree(snap, out)
    wal = out / "fe.sqlite3-wal"
    if name == "wal-cut" and wal.exists() and wal.stat().st_size:
        with open(wal, "r+b") as f:
            f.truncate(rng.randrange(wal.stat().st_size))
    if name == "no-shm":
        (out / "fe.sqlite3-shm").unlink(missing_ok=True)
    return out


@pytest.mark.slow
def test_the_database_syncs_every_commit(tmp_path: Path) -> None:
    conn = open_database(tmp_path / "fe.sqlite3")
    try:
        assert conn.execute("PRAGMA synchronous").fetchone()[0] == 2  # FULL
        assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    finally:
        conn.close()


@pytest.mark.slow
def test_database_files_copied_mid_write_reopen_whole(tmp_path: Path) -> None:
    db = tmp_path / "live" / "fe.sqlite3"
    db.parent.mkdir()
    proc = subprocess.Popen(
        [sys.executable, "-m", "tests.unit.sessions.crash_child", str(db), "power", "0.005"],
        cwd=ROOT, stdout=subprocess.DEVNULL,
    )  # fmt: skip
    rng = random.Random(5)
    snaps = []
    try:
        time.sleep(0.3)
        for n in range(SNAPSHOTS):
            time.sleep(rng.uniform(0.02, 0.4))
            os.kill(proc.pid, signal.SIGSTOP)
            try:
                snaps.append(tmp_path / f"snap{n:02d}")
                _snapshot(db, snaps[-1])
            finally:
                os.kill(proc.pid, signal.SIGCONT)
    finally:
        proc.kill()
        proc.wait(10)
    previous: list[int] = []
    with_wal = 0
    for snap in snaps:
        as_was = _words(_variant(snap, "as-was", rng))
        assert as_was == list(range(len(as_was))), f"{snap.name}: holes in the words"
        assert len(as_was) >= len(previous), f"{snap.name}: fewer words than a copy before it"
        previous = as_was
        cut = _words(_variant(snap, "wal-cut", rng))
        assert cut == list(range(len(cut))) and len(cut) <= len(as_was), snap.name
        no_shm = _words(_variant(snap, "no-shm", rng))
        assert no_shm == as_was, f"{snap.name}: the -shm is only an index; without it, the same"
        with_wal += (snap / "fe.sqlite3-wal").exists()
    assert len(previous) > 100  # the writer got far: the copies were taken mid-write
    assert with_wal >= SNAPSHOTS // 2
