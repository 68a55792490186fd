"""Glove driver CPU at 10 cells/s, as % of one core.

Runs the driver (heartbeat thread, event thread, regulation) against the board simulator on the
real clock for a number of seconds, presenting 10 cells per second. The simulator's own CPU (which
on the glove is the board's firmware, not the Pi) is measured separately, per thread, around every
bus call, and reported apart. The target is <= 5 % of one core.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Sequence

from drivers.glove import GloveDriver, GloveSimulator

SECONDS = 10.0
CELLS_PER_S = 10


class _TimedSim:
    """Forwards to the simulator, adding up the CPU time spent inside it (any thread)."""

    def __init__(self, sim: GloveSimulator) -> None:
        self.sim = sim
        self.cpu_s = 0.0
        self._lock = threading.Lock()

    def _timed(self, fn, *args):  # type: ignore[no-untyped-def]
        t = time.thread_time()
        try:
            return fn(*args)
        finally:
            spent = time.thread_time() - t
            with self._lock:
                self.cpu_s += spent

    def read_i2c_block_data(self, a: int, r: int, n: int, force: bool | None = None) -> list[int]:
        return self._timed(self.sim.read_i2c_block_data, a, r, n)  # type: ignore[no-any-return]

    def write_i2c_block_data(
        self, a: int, r: int, data: Sequence[int], force: bool | None = None
    ) -> None:
        self._timed(self.sim.write_i2c_block_data, a, r, data)

    def read_byte_data(self, a: int, r: int, force: bool | None = None) -> int:
        return self._timed(self.sim.read_byte_data, a, r)  # type: ignore[no-any-return]

    def write_byte_data(self, a: int, r: int, v: int, force: bool | None = None) -> None:
        self._timed(self.sim.write_byte_data, a, r, v)

    def write_byte(self, a: int, v: int, force: bool | None = None) -> None:
        self._timed(self.sim.write_byte, a, v)

    def close(self) -> None:
        pass


def main() -> dict[str, object]:
    sim = GloveSimulator()
    bus = _TimedSim(sim)
    driver = GloveDriver(bus).open()
    try:
        time.sleep(0.5)
        bus.cpu_s = 0.0
        cpu0, wall0 = time.process_time(), time.monotonic()
        k = 0
        next_t = wall0
        while time.monotonic() - wall0 < SECONDS:
            driver.present_cell(1 + k % 63, 1.0 / CELLS_PER_S)
            k += 1
            next_t += 1.0 / CELLS_PER_S
            time.sleep(max(0.0, next_t - time.monotonic()))
        cpu = time.process_time() - cpu0
        wall = time.monotonic() - wall0
        sim_cpu = bus.cpu_s
    finally:
        driver.close()
    return {
        "seconds": round(wall, 2),
        "cells": k,
        "driver_cpu_percent_of_one_core": round(100 * (cpu - sim_cpu) / wall, 2),
        "simulator_cpu_percent_of_one_core": round(100 * sim_cpu / wall, 2),
        "process_cpu_percent_of_one_core": round(100 * cpu / wall, 2),
        "target_percent": 5.0,
    }


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
