"""The simulated firmware's pulse schedule: segments of constant settings on a 10 us timer.

Within a pulse slot the board drives the electrodes of the dot mask one after another through its
single HV converter (so at most one electrode carries current at any instant); slots repeat at
the pulse rate within a burst and bursts repeat at the burst rate. If the electrodes do not fit
in a slot, or the pulses in a burst, the board stretches the period.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

TIMER_US = 10


def ceil_tick(t_us: float) -> int:
    return math.ceil(t_us / TIMER_US) * TIMER_US


def round_tick(t_us: float) -> int:
    return max(TIMER_US, round(t_us / TIMER_US) * TIMER_US)


@dataclass
class Segment:
    """Pulses that start in [start_us, end_us) with one set of settings."""

    start_us: int
    end_us: float  # math.inf while the segment is the board's current one
    anchor_us: int  # start of burst 0
    order: tuple[int, ...]  # electrodes pulsed in each slot, in this order
    v_pos: tuple[float, ...]  # commanded volts of the first phase, per electrode slot 0-7
    v_neg: tuple[float, ...]
    phase_width_us: int
    pulse_us: int  # one electrode's pulse, settling included
    period_us: int
    burst_pulses: int
    burst_period_us: int
    limit_a: float  # CURRENT_LIMIT_UA: the board's clamp, an over-current when it binds
    # ELECTRODE_LIMIT_UA per electrode slot 0-7 (firmware 1.3): each electrode's own clamp,
    # which holds the current without a fault; empty on boards without it.
    electrode_limit_a: tuple[float, ...] = ()

    def clamp_a(self, electrode: int) -> float:
        """The clamp electrode ``electrode``'s pulses meet: the lower of the two limits."""
        if not self.electrode_limit_a:
            return self.limit_a
        return min(self.limit_a, self.electrode_limit_a[electrode])

    def electrode_limit_binds(self, electrode: int) -> bool:
        """True when the electrode's own limit, not the board's clamp, is the lower one."""
        return bool(self.electrode_limit_a) and self.electrode_limit_a[electrode] < self.limit_a

    @property
    def burst_span_us(self) -> int:
        return (self.burst_pulses - 1) * self.period_us + len(self.order) * self.pulse_us

    def pulses(self, lo_us: float, hi_us: float) -> Iterator[tuple[int, int]]:
        """(start_us, electrode) of this segment's pulses starting in [lo_us, hi_us), in order."""
        lo = max(lo_us, self.start_us)
        hi = min(hi_us, self.end_us)
        if hi <= lo or not self.order:
            return
        first = max(0, int((lo - self.anchor_us - self.burst_span_us) // self.burst_period_us))
        burst = first
        while True:
            burst_start = self.anchor_us + burst * self.burst_period_us
            if burst_start >= hi:
                return
            for j in range(self.burst_pulses):
                slot = burst_start + j * self.period_us
                if slot >= hi:
                    break
                for k, electrode in enumerate(self.order):
                    t = slot + k * self.pulse_us
                    if lo <= t < hi:
                        yield t, electrode
            burst += 1

    def in_progress_end_us(self, t_us: int) -> int:
        """End of the pulse running at t_us (t_us itself if none is running)."""
        end = t_us
        for start, _e in self.pulses(t_us - self.pulse_us + 1, t_us + 1):
            end = max(end, start + self.pulse_us)
        return end


def stretched_periods(
    electrodes: int, pulse_us: int, pulse_rate_hz: int, burst_pulses: int, burst_rate_hz: int
) -> tuple[int, int]:
    """(pulse period, burst period) in us as the board runs them."""
    period = max(round_tick(1e6 / pulse_rate_hz), electrodes * pulse_us)
    burst_period = max(round_tick(1e6 / burst_rate_hz), burst_pulses * period)
    return period, burst_period
