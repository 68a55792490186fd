"""Glove latency: a cell requested -> its first pulse on the simulated bus (median, ms).

The board simulator runs on the real clock with the driver's heartbeat thread running, as in
use; the first pulse is read from the simulator's own pulse schedule. The target is <= 5 ms.
"""

from __future__ import annotations

import json
import statistics
import time

from drivers.glove import GloveDriver, GloveSimulator

CELLS = 200
CELL_S = 0.1  # 10 cells per second


def main() -> dict[str, object]:
    sim = GloveSimulator()
    driver = GloveDriver(sim).open()
    latencies_ms: list[float] = []
    call_ms: list[float] = []
    try:
        time.sleep(0.6)  # past the soft start
        for k in range(CELLS):
            cell = 1 + k % 63
            t_request = time.monotonic()
            driver.present_cell(cell, CELL_S)
            call_ms.append((time.monotonic() - t_request) * 1000)
            time.sleep(CELL_S)
            starts = [
                r.start_us / 1e6
                for r in sim.pulse_records(t_request, t_request + CELL_S)
                if r.start_us / 1e6 >= t_request
            ]
            if starts:
                latencies_ms.append((min(starts) - t_request) * 1000)
    finally:
        driver.close()
    latencies_ms.sort()
    return {
        "cells": CELLS,
        "cells_with_a_pulse": len(latencies_ms),
        "median_ms": round(statistics.median(latencies_ms), 3),
        "p95_ms": round(latencies_ms[int(0.95 * (len(latencies_ms) - 1))], 3),
        "max_ms": round(latencies_ms[-1], 3),
        "present_cell_call_median_ms": round(statistics.median(call_ms), 3),
        "target_ms": 5.0,
        "note": "includes the simulated firmware's 20 us start latency and 10 us timer grid",
    }


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
