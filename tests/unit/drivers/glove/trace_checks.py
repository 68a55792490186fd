"""Invariants measured on the simulator's electrode trace (what flowed), not on the driver."""

from __future__ import annotations

import numpy as np

from drivers.glove.simulator import GloveSimulator
from drivers.glove.trace import render_trace

DENSE_HZ = 1_000_000


def max_abs(sim: GloveSimulator, t0_s: float, t1_s: float) -> tuple[float, float]:
    """(max |current| mA, max |voltage| V) over a window, all electrodes."""
    max_ma = max_v = 0.0
    t = t0_s
    while t < t1_s:
        tr = render_trace(sim, t, min(t1_s, t + 0.2), DENSE_HZ)
        if tr.current_ma.size:
            max_ma = max(max_ma, float(np.abs(tr.current_ma).max()))
            max_v = max(max_v, float(np.abs(tr.voltage_v).max()))
        t += 0.2
    return max_ma, max_v


def pulse_charges(sim: GloveSimulator, t0_s: float, t1_s: float) -> list[tuple[float, float]]:
    """(net charge, first-phase charge) in nC of every pulse in the window, from the trace.

    The window of each pulse comes from the board's schedule; the charge is the sum of the
    rendered current samples in it.
    """
    out = []
    for rec in sim.pulse_records(t0_s, t1_s):
        start = rec.start_us / 1e6
        end = start + rec.wave.duration_us / 1e6
        if end > min(t1_s, sim.now_s()):
            continue  # still running: its second phase has not happened yet
        tr = render_trace(sim, start, end, DENSE_HZ, electrodes=[rec.electrode])
        amps_ma = tr.current_ma[0]
        dt_s = 1.0 / DENSE_HZ
        net_nc = float(amps_ma.sum()) * dt_s * 1e6
        phase_nc = float(np.clip(amps_ma, 0, None).sum()) * dt_s * 1e6
        out.append((net_nc, phase_nc))
    return out


def last_activity_s(sim: GloveSimulator, t0_s: float, t1_s: float) -> float | None:
    """Time of the last sample in the window with any voltage or current on any electrode."""
    tr = render_trace(sim, t0_s, t1_s, DENSE_HZ)
    active = (tr.current_ma != 0).any(axis=0) | (tr.voltage_v != 0).any(axis=0)
    idx = np.nonzero(active)[0]
    return float(tr.t_s[idx[-1]]) if len(idx) else None


def first_activity_s(sim: GloveSimulator, t0_s: float, t1_s: float) -> float | None:
    tr = render_trace(sim, t0_s, t1_s, DENSE_HZ)
    active = (tr.current_ma != 0).any(axis=0) | (tr.voltage_v != 0).any(axis=0)
    idx = np.nonzero(active)[0]
    return float(tr.t_s[idx[0]]) if len(idx) else None
