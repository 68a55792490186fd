"""Property: per-electrode gains never let any electrode past its bound or past the ramp.

Random limits, gains (zeros and ones included), intensity requests, cells and gain changes; the
check is on the simulator's trace (every finished pulse's peak |current|, edges included) against
an envelope computed from the commands alone: an electrode's current is never above the limit
times its gain, never above the soft start's 4 mA/s from the arm, and after a gain change never
above its previous bound plus 4 mA/s since the change. So a raised gain ramps, a lowered gain
holds from the next pulse, a gain of 0 carries nothing, and a pulse sent to learn an impedance
stays under the ramped level. The one sensing pulse per electrode at open stays at 0.25 mA.
"""

from __future__ import annotations

from typing import Any

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from drivers.glove import GloveDriver, GloveSimulator, ManualClock, StimulationSettings
from drivers.glove import registers as R
from drivers.glove.errors import StimulationStopped
from drivers.glove.safety import PROBE_MAX_MA
from drivers.glove.settings import MAX_RAMP_MA_PER_S
from drivers.glove.trace_checks import TimedBus
from tests.unit.drivers.glove.trace_checks import pulse_peaks

TICK_S = 2e-6  # a pulse this close after a change may still be scheduled with the old values

gain = st.one_of(st.just(0.0), st.just(1.0), st.floats(0.0, 1.0))
gains = st.tuples(gain, gain, gain, gain, gain, gain)
limits = st.builds(
    StimulationSettings,
    profile_intensity_ma=st.floats(0.2, 10.0),
    clinician_ceiling_ma=st.floats(0.2, 10.0),
    electrode_gains=gains,
)
command = st.one_of(
    st.tuples(st.just("gains"), gains),
    st.tuples(st.just("intensity"), st.floats(0.0, 12.0)),
    st.tuples(st.just("stronger")),
    st.tuples(st.just("weaker")),
    st.tuples(st.just("cell"), st.integers(0, 63), st.one_of(st.none(), st.floats(0.02, 0.3))),
    st.tuples(st.just("wait"), st.floats(0.005, 0.3)),
    st.tuples(st.just("blank")),
)


def run(s: StimulationSettings, commands: list[tuple[Any, ...]]) -> dict[str, Any]:
    clock = ManualClock()
    sim = GloveSimulator(clock, sweat_drop=0.0)
    bus = TimedBus(sim, clock)
    driver = GloveDriver(bus, s, clock=clock, background=False)
    driver.open()
    t_opened = clock.now()  # the impedance probe ran in open()
    arms = [t for t, op, reg, data in bus.log if op == "write" and reg == R.ARM.address]
    assert s.electrode_gains is not None
    changes: list[tuple[float, tuple[float, ...]]] = [(arms[-1], s.electrode_gains)]
    for cmd in commands:
        try:
            if cmd[0] == "gains":
                driver.set_electrode_gains(cmd[1])
                changes.append((clock.now(), cmd[1]))
            elif cmd[0] == "intensity":
                driver.set_intensity(cmd[1])
            elif cmd[0] == "stronger":
                driver.stronger()
            elif cmd[0] == "weaker":
                driver.weaker()
            elif cmd[0] == "cell":
                driver.present_cell(cmd[1], cmd[2])
            elif cmd[0] == "wait":
                driver.wait(cmd[1])
            else:
                driver.blank()
        except StimulationStopped:
            pass
    driver.wait(0.05)
    t_end = clock.now()
    fault = driver.fault
    driver.close()
    return {
        "sim": sim,
        "t_end": t_end,
        "changes": changes,
        "fault": fault,
        "limit": s.max_current_ma,
        "t_opened": t_opened,
    }


def envelope_ma(
    changes: list[tuple[float, tuple[float, ...]]], limit_ma: float, electrode: int, t: float
) -> float:
    """The most current ``electrode`` may carry in a pulse starting at ``t``."""
    bound = MAX_RAMP_MA_PER_S * max(0.0, t - changes[0][0])  # the soft start from the arm
    caps = [(t_k, limit_ma * g[electrode]) for t_k, g in changes if t_k <= t]
    if any(t - t_k < TICK_S for t_k, _cap in caps[1:]):
        # Scheduled at the very moment of a change: either side's values may apply.
        return min(bound, max(cap for _t, cap in caps))
    for k, (_t_k, cap) in enumerate(caps):
        if k + 1 < len(caps):
            # That piece ended below its cap; from then on the level can only have ramped.
            bound = min(bound, cap + MAX_RAMP_MA_PER_S * (t - caps[k + 1][0]))
        else:
            bound = min(bound, cap)  # the piece the pulse is in
    return bound


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(s=limits, commands=st.lists(command, min_size=1, max_size=14))
def test_no_electrode_passes_its_gain_bound_or_the_ramp(
    s: StimulationSettings, commands: list[tuple[Any, ...]]
) -> None:
    out = run(s, [("cell", 0x3F, None), ("wait", 0.2), *commands, ("wait", 0.2)])
    sim, changes, limit = out["sim"], out["changes"], out["limit"]
    assert out["fault"] is None, f"a gain change must never fault: {out['fault']}"
    peaks = pulse_peaks(sim, changes[0][0], out["t_end"])
    initial = changes[0][1]
    probes = [p for p in peaks if p[0] < out["t_opened"]]
    for _start, e, peak_ma in probes:  # a sensing pulse, held at 0.25 mA by the board
        assert peak_ma <= min(PROBE_MAX_MA, limit * initial[e]) + 1e-9, (e, peak_ma)
    assert {e for _s, e, _p in probes} <= {e for e, g in enumerate(initial) if g}
    peaks = [p for p in peaks if p[0] >= out["t_opened"]]
    event(f"pulses: {'none' if not peaks else 'some' if len(peaks) < 300 else 'many'}")
    event(f"gain changes: {len(changes) - 1}")
    for start, e, peak_ma in peaks:
        bound = envelope_ma(changes, limit, e, start)
        assert peak_ma <= bound + 1e-9, (
            f"electrode {e} at {start - changes[0][0]:.4f} s: {peak_ma:.4f} mA > {bound:.4f} mA"
        )
