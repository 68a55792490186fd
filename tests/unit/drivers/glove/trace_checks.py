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


def pulse_peaks(
    sim: GloveSimulator, t0_s: float, t1_s: float, electrode: int | None = None
) -> list[tuple[float, int, float]]:
    """(start s, electrode, peak |current| mA) of every finished pulse in the window, from the
    trace (edges included)."""
    out = []
    for rec in sim.pulse_records(t0_s, t1_s):
        if electrode is not None and rec.electrode != electrode:
            continue
        start = rec.start_us / 1e6
        end = start + rec.wave.duration_us / 1e6
        if end > min(t1_s, sim.now_s()):
            continue
        tr = render_trace(sim, start, end, DENSE_HZ, electrodes=[rec.electrode])
        out.append((start, rec.electrode, float(np.abs(tr.current_ma[0]).max())))
    return out


def plateaus(
    sim: GloveSimulator, t0_s: float, t1_s: float, electrode: int, phase_width_us: int = 100
) -> list[tuple[float, float]]:
    """(start s, mA) of each pulse's first-phase plateau on one electrode: the mean of the trace
    over the last 10 us of the phase."""
    out = []
    for rec in sim.pulse_records(t0_s, t1_s):
        if rec.electrode != electrode:
            continue
        start = rec.start_us / 1e6
        end = start + phase_width_us / 1e6
        if end > min(t1_s, sim.now_s()):
            continue
        tr = render_trace(sim, end - 10e-6, end, DENSE_HZ, electrodes=[electrode])
        out.append((start, float(tr.current_ma[0].mean())))
    return out


def electrode_peak_ma(sim: GloveSimulator, t0_s: float, t1_s: float) -> list[float]:
    """Max |current| in mA per electrode over a window (every sample, not only pulses)."""
    peaks = [0.0] * sim.electrodes
    t = t0_s
    while t < t1_s:
        tr = render_trace(sim, t, min(t1_s, t + 0.2), DENSE_HZ)
        if tr.current_ma.size:
            for k, e in enumerate(tr.electrodes):
                peaks[e] = max(peaks[e], float(np.abs(tr.current_ma[k]).max()))
        t += 0.2
    return peaks
