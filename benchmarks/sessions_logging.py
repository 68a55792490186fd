"""CPU the session log costs while reading at 10 cells a second (target: <= 2 % of one core).

Each tenth of a second a cell (as a word record) goes to the log, and each second six electrode
summaries, as the glove driver's telemetry would; the writer commits in WAL mode at least every
half second. The figure is the process's CPU time over the run, minus the same loop without the
log, as a share of one core.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from pathlib import Path

from app.sessions import events as ev
from app.sessions.writer import SessionLog

CELLS_PER_S = 10
ELECTRODES = 6


def _loop(seconds: float, session: object | None) -> tuple[float, float, int]:
    """Run at CELLS_PER_S for ``seconds``; returns (cpu_s, wall_s, records)."""
    period = 1.0 / CELLS_PER_S
    records = 0
    cpu0, wall0 = time.process_time(), time.monotonic()
    next_t = wall0
    tick = 0
    while time.monotonic() - wall0 < seconds:
        if session is not None:
            session.record(ev.WordPresented("cell", (0b011011,)))  # type: ignore[attr-defined]
            records += 1
            if tick % CELLS_PER_S == 0:
                for e in range(1, ELECTRODES + 1):
                    session.record(ev.ElectrodeSummary(e, 1.4, 2.1, 75.0, 42.0))  # type: ignore[attr-defined]
                    records += 1
        tick += 1
        next_t += period
        time.sleep(max(0.0, next_t - time.monotonic()))
    return time.process_time() - cpu0, time.monotonic() - wall0, records


def main(seconds: float | None = None) -> dict[str, object]:
    seconds = seconds or float(os.environ.get("FINGEREYE_BENCH_SECONDS", "30"))
    with tempfile.TemporaryDirectory() as tmp:
        baseline_cpu, baseline_wall, _ = _loop(min(10.0, seconds), None)
        log = SessionLog(Path(tmp) / "fe.sqlite3")
        session = log.start(ev.SessionStart("bench", "simulated", {"intensity_ma": 2.0}, "braille"))
        log.flush()
        cpu, wall, records = _loop(seconds, session)
        t0 = time.monotonic()
        session.end()
        log.close()
        close_s = time.monotonic() - t0
        cpu_pct = 100.0 * (cpu / wall - baseline_cpu / baseline_wall)
    return {
        "cells_per_s": CELLS_PER_S,
        "electrodes": ELECTRODES,
        "seconds": round(wall, 1),
        "records": records,
        "records_written": log.written_records,
        "cpu_percent_of_one_core": round(cpu_pct, 3),
        "cpu_percent_with_loop": round(100.0 * cpu / wall, 3),
        "close_s": round(close_s, 3),
        "target_percent": 2.0,
        "meets_target": cpu_pct <= 2.0,
    }


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
