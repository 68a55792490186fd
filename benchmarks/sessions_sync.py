"""What `synchronous=FULL` costs against `NORMAL` for the session log at 10 cells a second.

With WAL, NORMAL syncs the WAL only at checkpoints: a power cut can lose the transactions since
the last one (the database stays consistent). FULL syncs the WAL at every commit, so a commit
that returned survives a power cut. The session log commits about twice a second (every 0.5 s,
and at once for urgent records), so the cost is one fsync per commit. Measured here on the real
disk (not tmpfs): the writer's commit time (a flush barrier, timed from the reading thread) and
the process's CPU over the run, for each mode, with the workload of benchmarks/sessions_logging.

usage: python -m benchmarks.sessions_sync   (FINGEREYE_BENCH_SECONDS: seconds per mode, 20)
"""

from __future__ import annotations

import json
import os
import sqlite3
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from app.sessions import events as ev
from app.sessions.schema import open_database
from app.sessions.writer import SessionLog

CELLS_PER_S = 10
ELECTRODES = 6
FLUSH_EVERY_S = 0.5


def _connect_with(mode: str) -> Any:
    def connect(path: Path) -> sqlite3.Connection:
        conn = open_database(path)
        conn.execute(f"PRAGMA synchronous={mode}")
        return conn

    return connect


def measure(mode: str, seconds: float, folder: Path) -> dict[str, Any]:
    log = SessionLog(folder / f"sync-{mode}.sqlite3", connect=_connect_with(mode))
    session = log.start(ev.SessionStart("bench", "simulated", {"intensity_ma": 2.0}, "braille"))
    flush_ms: list[float] = []
    period = 1.0 / CELLS_PER_S
    cpu0, wall0 = time.process_time(), time.monotonic()
    next_t, next_flush, tick = wall0, wall0 + FLUSH_EVERY_S, 0
    while time.monotonic() - wall0 < seconds:
        session.record(ev.WordPresented("cell", (0b011011,)))
        if tick % CELLS_PER_S == 0:
            for e in range(1, ELECTRODES + 1):
                session.record(ev.ElectrodeSummary(e, 1.4, 2.1, 75.0, 42.0))
        if time.monotonic() >= next_flush:
            t = time.perf_counter()
            log.flush()  # a commit now, as the writer's own every half second
            flush_ms.append((time.perf_counter() - t) * 1000)
            next_flush += FLUSH_EVERY_S
        tick += 1
        next_t += period
        time.sleep(max(0.0, next_t - time.monotonic()))
    cpu, wall = time.process_time() - cpu0, time.monotonic() - wall0
    session.end()
    log.close()
    flush_ms.sort()
    return {
        "commits": len(flush_ms),
        "commit_ms_median": round(statistics.median(flush_ms), 2),
        "commit_ms_p95": round(flush_ms[int(0.95 * (len(flush_ms) - 1))], 2),
        "commit_ms_max": round(flush_ms[-1], 2),
        "cpu_percent_of_one_core": round(100.0 * cpu / wall, 3),
    }


def main(seconds: float | None = None) -> dict[str, Any]:
    seconds = seconds or float(os.environ.get("FINGEREYE_BENCH_SECONDS", "20"))
    # Beside the project, on the real disk: /tmp may be tmpfs, where fsync costs nothing.
    base = Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory(prefix=".sync-bench-", dir=base) as tmp:
        result: dict[str, Any] = {"cells_per_s": CELLS_PER_S, "seconds_per_mode": seconds}
        for mode in ("NORMAL", "FULL", "NORMAL", "FULL"):  # twice each, interleaved
            key = mode.lower()
            run = measure(mode, seconds, Path(tmp))
            result.setdefault(key, []).append(run)
    result["load"] = Path("/proc/loadavg").read_text().split()[:3]
    return result


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
