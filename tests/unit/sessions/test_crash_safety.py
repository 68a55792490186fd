"""SIGKILL at random moments loses at most the last second and never corrupts the database."""

from __future__ import annotations

import os
import random
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
KILLS = 50


def _integrity(db: Path) -> str:
    conn = sqlite3.connect(db)
    try:
        return str(conn.execute("PRAGMA integrity_check").fetchone()[0])
    finally:
        conn.close()


@pytest.mark.slow  # about 45 s: 50 processes started and killed
def test_fifty_random_kills_lose_at_most_the_last_second(tmp_path: Path) -> None:
    db = tmp_path / "fe.sqlite3"
    rng = random.Random(8)
    worst_loss_s = 0.0
    checked = 0
    for run in range(KILLS):
        proc = subprocess.Popen(
            [sys.executable, "-m", "tests.unit.sessions.crash_child", str(db), str(run)],
            cwd=ROOT,
            stdout=subprocess.PIPE,
            text=True,
        )
        assert proc.stdout is not None
        if run % 5 == 0:
            # Some kills land during start-up: migrations, opening, the session's first row.
            time.sleep(rng.uniform(0.0, 0.3))
        else:
            assert proc.stdout.readline().strip() == "ready"
            time.sleep(rng.uniform(0.1, 1.6))
        t_kill = time.time()
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
        lines = proc.stdout.read().splitlines()
        proc.stdout.close()
        sent = [(int(s), float(t)) for s, t in (ln.split() for ln in lines if ln != "ready")]

        assert _integrity(db) == "ok", f"database damaged after kill {run}"
        if not db.exists() or not sent:
            continue
        conn = sqlite3.connect(db)
        rows = conn.execute(
            "SELECT word FROM words w JOIN sessions s ON s.id = w.session_id WHERE s.user = ?",
            (f"crash-{run}",),
        ).fetchall()
        conn.close()
        saved = sorted(int(r[0].split(":")[1]) for r in rows)
        # Batches commit whole and in order: what survives is a prefix, with no holes.
        assert saved == list(range(len(saved))), f"run {run}: holes in {saved}"
        lost = [t for seq, t in sent if seq >= len(saved)]
        if lost:
            worst_loss_s = max(worst_loss_s, t_kill - min(lost))
        checked += 1
    print(f"worst loss {worst_loss_s:.3f} s over {checked} checked kills")
    assert checked >= KILLS * 0.7, "too few runs got far enough to check"
    assert worst_loss_s <= 1.0, f"a kill lost {worst_loss_s:.2f} s of records"
    assert _integrity(db) == "ok"
