"""Property-based safety: random settings, commands, bus errors and faults; invariants on the trace.

Every invariant is measured on the simulator's electrode trace (what flowed) or on the wire
(heartbeats and arm writes as the board saw them), never on the driver's own bookkeeping.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from drivers.glove import GloveSimulator, StimulationSettings
from drivers.glove.trace import render_trace
from drivers.glove.trace_checks import (
    SequenceRun,
    next_arm_after,
    pulse_charges,
    run_sequence,
    wire_deadlines,
)

profile_settings = st.builds(
    StimulationSettings,
    profile_intensity_ma=st.floats(0.2, 10.0),
    clinician_ceiling_ma=st.floats(0.2, 10.0),
    phase_width_us=st.integers(5, 50).map(lambda k: 10 * k),
    pulse_rate_hz=st.integers(50, 1000),
    burst_pulses=st.integers(1, 8),
    burst_rate_hz=st.integers(5, 40),
    charge_per_phase_limit_uc=st.floats(0.2, 3.0),
)

limits = st.builds(
    StimulationSettings,
    profile_intensity_ma=st.floats(0.2, 10.0),
    clinician_ceiling_ma=st.floats(0.2, 10.0),
)

command = st.one_of(
    st.tuples(st.just("settings"), limits),
    st.tuples(st.just("cell"), st.integers(0, 255), st.one_of(st.none(), st.floats(0.02, 0.3))),
    st.tuples(st.just("intensity"), st.floats(-1.0, 15.0)),
    st.tuples(st.just("stronger")),
    st.tuples(st.just("weaker")),
    st.tuples(st.just("level"), st.integers(0, 10)),
    st.tuples(st.just("wait"), st.floats(0.005, 0.25)),
    st.tuples(st.just("stall"), st.floats(0.03, 0.2)),
    st.tuples(
        st.just("fault"),
        st.sampled_from(["short", "open", "overcurrent", "i2c", "crc", "watchdog", "sensor"]),
    ),
    # a contact fault on one electrode: the board finds a short only by driving that electrode
    st.tuples(
        st.just("fault"), st.sampled_from(["short", "open", "overcurrent"]), st.integers(0, 5)
    ),
    st.tuples(st.just("recover")),
    st.tuples(st.just("rearm")),
    st.tuples(st.just("stop")),
    st.tuples(st.just("blank")),
)


def run(s: StimulationSettings, commands: list[tuple[Any, ...]]) -> SequenceRun:
    return run_sequence(s, commands)


def activity(
    sim: GloveSimulator, t0: float, t1: float, rate: float = 200_000
) -> tuple[float, float]:
    """Max |current| and |voltage| in a window; also checks one electrode at a time."""
    max_ma = max_v = 0.0
    t = t0
    while t < t1:
        tr = render_trace(sim, t, min(t1, t + 0.25), rate)
        if tr.current_ma.size:
            assert (tr.current_ma != 0).sum(axis=0).max() <= 1, "two electrodes at once"
            max_ma = max(max_ma, float(np.abs(tr.current_ma).max()))
            max_v = max(max_v, float(np.abs(tr.voltage_v).max()))
        t += 0.25
    return max_ma, max_v


@settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(s=profile_settings, commands=st.lists(command, min_size=1, max_size=18))
def test_no_command_sequence_breaks_the_limits(
    s: StimulationSettings, commands: list[tuple[Any, ...]]
) -> None:
    # Start stimulating so that most sequences have pulses for the faults to interrupt.
    out = run(s, [("cell", 0x3F, None), ("wait", 0.25), *commands])
    sim = out.sim
    # 1. Never more than min(profile, ceiling, 10 mA, charge and density limits), nor +-300 V;
    #    a new limit holds from one pulse after it was set (the pulse in progress completes).
    changes = out.limits
    pulse_s = s.pulse_length_us / 1e6 + 10e-6
    for k, (t, limit_ma) in enumerate(changes):
        t_end = changes[k + 1][0] if k + 1 < len(changes) else out.t1
        earlier = max(lim for _t, lim in changes[: k + 1])  # the pulse in progress may use it
        if k and t_end > t:
            edge_ma, _v = activity(sim, t, min(t + pulse_s, t_end), 1_000_000)
            assert edge_ma <= earlier + 1e-9
        if t_end > t + pulse_s or k == 0:
            start = t if k == 0 else t + pulse_s
            max_ma, max_v = activity(sim, start, t_end, 1_000_000)
            assert max_ma <= limit_ma + 1e-9
            assert max_v <= 300.0
        assert limit_ma <= min(10.0, s.charge_per_phase_limit_uc / s.phase_width_us * 1000)
    # 2. Every biphasic pulse is charge-balanced within 1% (a sample of up to 150 pulses).
    charges = pulse_charges(sim, out.t0, out.t1)
    event(f"pulses: {'none' if not charges else 'some' if len(charges) < 500 else 'many'}")
    event(f"faults injected: {len(out.injected)}")
    event(f"wire fault moments: {len(wire_deadlines(out))}")
    for net, phase in charges[:: max(1, len(charges) // 150)]:
        assert abs(net) <= 0.01 * phase + 1e-9
    # 3. Zero output within one pulse after a fault, a missed heartbeat, a stop or close,
    #    until the board is armed again.
    for t, index in out.deadlines + wire_deadlines(out):
        t_from, t_to = t + pulse_s, next_arm_after(out, index)
        if t_to > t_from:
            ma, v = activity(sim, t_from, t_to)
            assert ma == 0.0 and v == 0.0, f"output {ma} mA after a fault at {t - out.t0:.4f}"


@settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(
    s=profile_settings,
    kind=st.sampled_from(["short", "i2c", "crc", "watchdog", "stall", "stop"]),
    before_s=st.floats(0.0, 0.3),
    cell=st.integers(1, 63),
    after=st.lists(command, max_size=6),
)
def test_every_fault_zeroes_the_output_within_one_pulse(
    s: StimulationSettings,
    kind: str,
    before_s: float,
    cell: int,
    after: list[tuple[Any, ...]],
) -> None:
    trigger: tuple[Any, ...] = (
        ("stall", 0.15) if kind == "stall" else ("stop",) if kind == "stop" else ("fault", kind)
    )
    out = run(s, [("cell", cell, None), ("wait", 0.25 + before_s), trigger, ("wait", 0.2), *after])
    moments = out.deadlines + wire_deadlines(out)
    event(f"fault moments: {len(moments)}")
    pulse_s = s.pulse_length_us / 1e6 + 10e-6
    for t, index in moments:
        t_from, t_to = t + pulse_s, next_arm_after(out, index)
        if t_to > t_from:
            ma, v = activity(out.sim, t_from, t_to)
            assert ma == 0.0 and v == 0.0, f"output {ma} mA after a fault at {t - out.t0:.4f}"
    max_ma, _ = activity(out.sim, out.t0, out.t1, 1_000_000)
    assert max_ma <= s.max_current_ma + 1e-9
