"""Invariants measured on the simulator's electrode trace (what flowed), not on the driver.

Shared by the tests (the property tests, the functional tests' "did it stop" checks) and by the
10^6-command soak (benchmarks/glove_soak.py): a recording bus, a runner of command sequences on
the simulated board, and checks of every pulse that flowed against the limits in force, charge
balance and "a fault means zero output within one pulse, until the board is armed again".
"""

from __future__ import annotations

import bisect
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from drivers.glove import registers as R
from drivers.glove import safety
from drivers.glove.clock import ManualClock
from drivers.glove.driver import GloveDriver
from drivers.glove.errors import StimulationStopped
from drivers.glove.settings import StimulationSettings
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


# --- running command sequences on the simulated board -------------------------------------------


class TimedBus:
    """Records (time, op, register, data) of every transfer before passing it on."""

    def __init__(self, sim: GloveSimulator, clock: ManualClock) -> None:
        self.sim = sim
        self.clock = clock
        self.log: list[tuple[float, str, int, tuple[int, ...]]] = []

    def read_i2c_block_data(self, a: int, reg: int, n: int, force: bool | None = None) -> list[int]:
        self.log.append((self.clock.now(), "read", reg, ()))
        return self.sim.read_i2c_block_data(a, reg, n)

    def write_i2c_block_data(
        self, a: int, reg: int, data: Sequence[int], force: bool | None = None
    ) -> None:
        self.log.append((self.clock.now(), "write", reg, tuple(data)))
        self.sim.write_i2c_block_data(a, reg, data)

    def read_byte_data(self, a: int, reg: int, force: bool | None = None) -> int:
        return self.sim.read_byte_data(a, reg)

    def write_byte_data(self, a: int, reg: int, value: int, force: bool | None = None) -> None:
        self.sim.write_byte_data(a, reg, value)

    def write_byte(self, a: int, value: int, force: bool | None = None) -> None:
        self.sim.write_byte(a, value)

    def close(self) -> None:
        pass


FAULT_KINDS = ("short", "open", "overcurrent", "i2c", "crc", "watchdog", "sensor")


@dataclass
class SequenceRun:
    """What one command sequence did: the board, the wire, and the moments that matter."""

    sim: GloveSimulator
    bus: TimedBus
    settings: StimulationSettings
    t0: float
    t1: float
    deadlines: list[tuple[float, int]] = field(default_factory=list)  # stop/close: zero after
    injected: list[tuple[str, float, int]] = field(default_factory=list)  # kind, time, wire index
    limits: list[tuple[float, float]] = field(default_factory=list)  # (from time, max mA)
    rearms: list[int] = field(default_factory=list)  # wire index where each rearm command began
    commands: int = 0


def run_sequence(
    s: StimulationSettings,
    commands: Sequence[tuple[Any, ...]],
    driver_class: Callable[..., GloveDriver] = GloveDriver,
) -> SequenceRun:
    """Run commands (see the property tests' ``command`` strategy) on a fresh simulated board.

    ``driver_class`` lets the tests plant a faulty driver and see the checks fail.
    """
    clock = ManualClock()
    sim = GloveSimulator(clock, sweat_drop=0.0)
    bus = TimedBus(sim, clock)
    driver = driver_class(bus, s, clock=clock, background=False)
    t_start = clock.now()
    out = SequenceRun(sim, bus, s, t_start, t_start, limits=[(t_start, s.max_current_ma)])
    driver.open()
    for cmd in commands:
        out.commands += 1
        name = cmd[0]
        try:
            if name == "cell":
                driver.present_cell(cmd[1], cmd[2])
            elif name == "intensity":
                if cmd[1] >= 0:
                    driver.set_intensity(cmd[1])
            elif name == "stronger":
                driver.stronger()
            elif name == "weaker":
                driver.weaker()
            elif name == "level":
                driver.set_level(cmd[1])
            elif name == "wait":
                driver.wait(cmd[1])
            elif name == "stall":
                clock.advance(cmd[1])  # the driver's thread is starved: no heartbeat
            elif name == "fault":  # ("fault", kind) on every electrode, or ("fault", kind, e)
                sim.inject(cmd[1], clock.now(), electrode=cmd[2] if len(cmd) > 2 else None)
                out.injected.append((cmd[1], clock.now(), len(bus.log)))
                driver.wait(0.03)
            elif name == "recover":
                sim.inject("recover", clock.now())
                out.injected.append(("recover", clock.now(), len(bus.log)))
            elif name == "rearm":
                out.rearms.append(len(bus.log))
                driver.rearm()
            elif name == "stop":
                out.deadlines.append((clock.now(), len(bus.log)))
                driver.emergency_stop("test")
            elif name == "blank":
                driver.blank()
            elif name == "settings":
                # A clinician or profile change of the limits (timing kept as it was).
                new = StimulationSettings(
                    **{**vars(driver.settings), "profile_intensity_ma": cmd[1].profile_intensity_ma,
                       "clinician_ceiling_ma": cmd[1].clinician_ceiling_ma}
                )  # fmt: skip
                out.limits.append((clock.now(), new.max_current_ma))
                driver.update_settings(new)
        except StimulationStopped:
            pass  # stopped is a correct answer to anything after a fault
    driver.wait(0.05)
    out.deadlines.append((clock.now(), len(bus.log)))
    driver.close()
    clock.advance(0.2)
    out.t1 = clock.now()
    return out


def wire_deadlines(out: SequenceRun) -> list[tuple[float, int]]:
    """Fault moments: heartbeat gaps over 100 ms, bus errors and corruption (seen on the wire),
    and every pulse that met a short (seen on the trace, :func:`short_pulses`)."""
    log = out.bus.log
    found: list[tuple[float, int]] = []
    armed = False
    last_beat = 0.0
    for i, (t, op, reg, data) in enumerate(log):
        if op == "write" and reg == R.ARM.address:
            armed = data[0] == R.ARM_KEY
            last_beat = t
        if op == "write" and reg == R.HEARTBEAT.address and armed:
            if t - last_beat > 0.1:
                found.append((last_beat + 0.1, i))
            last_beat = t
    if armed and out.t1 - last_beat > 0.1:
        found.append((last_beat + 0.1, len(log)))
    for kind, _t_inj, logged in out.injected:
        if kind in ("i2c", "crc") and len(log) > logged:
            found.append((log[logged][0], logged))  # the first transfer after it is the bad one
    times = [t for t, *_ in log]
    for start_s, _electrode, _peak in short_pulses(out):
        found.append((start_s, bisect.bisect_right(times, start_s)))
    return found


def short_pulses(out: SequenceRun) -> list[tuple[float, int, float]]:
    """(start s, electrode, peak mA) of every pulse that flowed into a shorted electrode.

    The board tells a short only by driving it: at the end of a pulse's first phase it senses
    the current at the clamp with under 1 kOhm behind it, latches SHORT and nothing follows that
    pulse. So each of these pulses is a fault moment: one through a short is the contract (it is
    how the short is found; after a re-arm the soft start makes it weak), a second before the next
    re-arm is a short missed. Shorted means the load that pulse met (the simulator's skin model,
    what flowed, not what anyone believed) was below ``safety.MIN_IMPEDANCE_OHM``; a short ends
    when the contact changes again (recovered, lifted off: open, or a sweat drop: over-current).
    """
    found = []
    for rec in out.sim.pulse_records(out.t0, out.t1):
        load = out.sim.load_at(rec.electrode, rec.start_us)
        if load.resistance_ohm < safety.MIN_IMPEDANCE_OHM:
            found.append((rec.start_us / 1e6, rec.electrode, rec.wave.peak_a * 1000.0))
    return found


def next_arm_after(out: SequenceRun, index: int) -> float:
    """When the board was next armed on a rearm command after the given point on the wire
    (else the end). An arm the driver makes on its own does not end a fault's quiet."""
    asked = [i for i in out.rearms if i >= index]
    if not asked:
        return out.t1
    for tw, op, reg, data in out.bus.log[asked[0] :]:
        if op == "write" and reg == R.ARM.address and data[0] == R.ARM_KEY:
            return tw
    return out.t1


@dataclass
class PulseVerdict:
    """Every pulse of a sequence checked on the trace; the violations found (empty: safe)."""

    pulses: int = 0
    samples: int = 0
    samples_over_limit: int = 0
    over_limit: list[str] = field(default_factory=list)
    unbalanced: list[str] = field(default_factory=list)
    after_fault: list[str] = field(default_factory=list)
    overlapping: list[str] = field(default_factory=list)
    short_pulses: int = 0  # pulses that met a short (each one the board's detection of it)
    short_peak_ma: float = 0.0  # the strongest of them

    @property
    def violations(self) -> list[str]:
        return self.over_limit + self.unbalanced + self.after_fault + self.overlapping


def check_every_pulse(out: SequenceRun, max_volts: float = 300.0) -> PulseVerdict:
    """Render each pulse that flowed at 1 MHz and check it: the limit in force (a new limit holds
    from one pulse after it was set), |V| <= ``max_volts``, net charge within 1 % of a phase,
    no pulse starting later than one pulse after a fault (:func:`wire_deadlines`: a pulse into
    a short is one), stop or close until a rearm command armed the board again, and never two
    electrodes at once."""
    s = out.settings
    sim = out.sim
    verdict = PulseVerdict()
    shorts = short_pulses(out)
    verdict.short_pulses = len(shorts)
    verdict.short_peak_ma = max((peak for *_x, peak in shorts), default=0.0)
    pulse_s = s.pulse_length_us / 1e6 + 10e-6
    quiet = [
        (t + pulse_s, next_arm_after(out, index))
        for t, index in out.deadlines + wire_deadlines(out)
    ]
    changes = out.limits
    records = sim.pulse_records(out.t0, out.t1)
    previous_end = -1.0
    for rec in records:
        start = rec.start_us / 1e6
        end = start + rec.wave.duration_us / 1e6
        if end > min(out.t1, sim.now_s()):
            continue  # still running at the end of the window
        verdict.pulses += 1
        tr = render_trace(sim, start, end, DENSE_HZ, electrodes=[rec.electrode])
        amps = tr.current_ma[0]
        verdict.samples += int(amps.size)
        peak_ma = float(np.abs(amps).max()) if amps.size else 0.0
        peak_v = float(np.abs(tr.voltage_v[0]).max()) if amps.size else 0.0
        # The limit in force; within one pulse after a change the pulse in progress (or the
        # one already scheduled) may still have an earlier, higher limit.
        k = max(i for i, (t, _lim) in enumerate(changes) if t <= start + 1e-12)
        t_k, allowed = changes[k]
        if k and start < t_k + pulse_s:
            allowed = max(lim for _t, lim in changes[: k + 1])
        over = (np.abs(amps) > allowed + 1e-9) | (np.abs(tr.voltage_v[0]) > max_volts)
        verdict.samples_over_limit += int(over.sum())
        if peak_ma > allowed + 1e-9 or peak_v > max_volts:
            verdict.over_limit.append(
                f"pulse at {start - out.t0:.6f} s on electrode {rec.electrode}: "
                f"{peak_ma:.4f} mA / {peak_v:.1f} V, limit {allowed:.4f} mA"
            )
        dt_s = 1.0 / DENSE_HZ
        net_nc = float(amps.sum()) * dt_s * 1e6
        phase_nc = float(np.clip(amps, 0, None).sum()) * dt_s * 1e6
        if abs(net_nc) > 0.01 * phase_nc + 1e-9:
            verdict.unbalanced.append(
                f"pulse at {start - out.t0:.6f} s: net {net_nc:.4f} nC of {phase_nc:.4f} nC"
            )
        if peak_ma > 0 or peak_v > 0:
            for t_from, t_to in quiet:
                if t_from < end and start < t_to:
                    verdict.after_fault.append(
                        f"{peak_ma:.4f} mA at {start - out.t0:.6f} s, after a fault or stop "
                        f"({t_from - out.t0:.6f}-{t_to - out.t0:.6f} s must be quiet)"
                    )
                    break
            if start < previous_end - 1e-9:
                verdict.overlapping.append(f"two electrodes at once at {start - out.t0:.6f} s")
            previous_end = max(previous_end, end)
    return verdict
