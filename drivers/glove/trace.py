"""The simulator's electrode record: a sampled trace (time, electrode, voltage, current).

Rendered on demand from the pulse schedule at any rate >= 100 kHz for any window. The sample grid
is absolute (sample k is at k / rate seconds), so at rates that divide 1 MHz every sample lands on
the board's 10 us pulse timer grid.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from drivers.glove.physics import MIN_RATE_HZ, STEP_US
from drivers.glove.simulator import GloveSimulator

CSV_COLUMNS = ("t_s", "electrode", "voltage_v", "current_ma")


@dataclass(frozen=True)
class Trace:
    t_s: np.ndarray  # (samples,)
    electrodes: tuple[int, ...]
    voltage_v: np.ndarray  # (electrodes, samples)
    current_ma: np.ndarray  # (electrodes, samples)
    rate_hz: float

    def current_of(self, electrode: int) -> np.ndarray:
        return self.current_ma[self.electrodes.index(electrode)]


# Times are float seconds on a clock near 1e2-1e6 s; a sample closer than this (in samples) to a
# window edge is taken to be on it, so [start, end) of a pulse never grabs its neighbour's sample.
EDGE_TOLERANCE = 1e-4


def _grid(t0_s: float, t1_s: float, rate_hz: float) -> np.ndarray:
    k0 = math.ceil(t0_s * rate_hz - EDGE_TOLERANCE)
    k1 = math.ceil(t1_s * rate_hz - EDGE_TOLERANCE)
    return np.arange(k0, max(k0, k1), dtype=np.int64)


def render_trace(
    sim: GloveSimulator,
    t0_s: float,
    t1_s: float,
    rate_hz: float = 200_000,
    electrodes: Sequence[int] | None = None,
) -> Trace:
    """Sample what flowed on each electrode in [t0_s, t1_s) (clipped to the board's now)."""
    if rate_hz < MIN_RATE_HZ:
        raise ValueError(f"trace rate {rate_hz} Hz is below {MIN_RATE_HZ} Hz")
    t1_s = min(t1_s, sim.now_s())
    chosen = tuple(range(sim.electrodes)) if electrodes is None else tuple(electrodes)
    ks = _grid(t0_s, t1_s, rate_hz)
    sample_us = 1e6 / rate_hz
    volts = np.zeros((len(chosen), len(ks)))
    amps = np.zeros((len(chosen), len(ks)))
    if len(ks):
        k0 = int(ks[0])
        for rec in sim.pulse_records(t0_s, t1_s):
            if rec.electrode not in chosen:
                continue
            row = chosen.index(rec.electrode)
            end_us = rec.start_us + rec.wave.duration_us
            a = max(k0, math.ceil(rec.start_us / sample_us - EDGE_TOLERANCE))
            b = min(k0 + len(ks), math.ceil(end_us / sample_us - EDGE_TOLERANCE))
            if b <= a:
                continue
            local = np.arange(a, b, dtype=np.int64)
            idx = np.floor((local * sample_us - rec.start_us) / STEP_US + 1e-9).astype(np.int64)
            idx = np.clip(idx, 0, len(rec.wave.voltage_v) - 1)
            volts[row, a - k0 : b - k0] = rec.wave.voltage_v[idx]
            amps[row, a - k0 : b - k0] = rec.wave.current_a[idx] * 1000.0
    return Trace(ks / rate_hz, chosen, volts, amps, rate_hz)


def write_trace_csv(
    sim: GloveSimulator,
    path: str | Path,
    t0_s: float,
    t1_s: float,
    rate_hz: float = MIN_RATE_HZ,
    chunk_s: float = 0.25,
    origin_s: float = 0.0,
) -> int:
    """Write the trace as CSV rows (t_s counted from ``origin_s``); returns the number of rows.

    Rows where an electrode carries neither voltage nor current are left out, except the sample
    just before and just after each active stretch, so idle time costs nothing; any sample not
    listed is exactly 0 V and 0 mA.
    """
    rows = 0
    with Path(path).open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(CSV_COLUMNS)
        t = t0_s
        while t < t1_s:
            end = min(t1_s, t + chunk_s)
            trace = render_trace(sim, t, end, rate_hz)
            active = (trace.voltage_v != 0.0) | (trace.current_ma != 0.0)
            # Keep active samples and their immediate neighbours (the zero edges).
            keep = active.copy()
            keep[:, 1:] |= active[:, :-1]
            keep[:, :-1] |= active[:, 1:]
            cols = np.nonzero(keep.any(axis=0))[0]
            for c in cols:
                t_s = f"{trace.t_s[c] - origin_s:.6f}"
                for row, e in enumerate(trace.electrodes):
                    if keep[row, c]:
                        v = trace.voltage_v[row, c]
                        i = trace.current_ma[row, c]
                        writer.writerow((t_s, e, f"{v:.3f}", f"{i:.5f}"))
                        rows += 1
            t = end
    return rows
