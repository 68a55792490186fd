"""The simulated board's analogue side: HV converter, electrode-skin loads, one biphasic pulse.

A pulse is computed once per distinct (command, load, clamp, phase width) at 0.5 us resolution
and cached; the simulator places these waveforms on its pulse schedule, so a trace of any window
is rendered on demand instead of storing every sample. What the board's firmware senses of a
pulse (``PulseSense``) needs no samples and no NumPy: the glove service's simulator runs on it
alone, and NumPy (over 100 MB of the service's locked memory) is loaded only for a trace.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING

from drivers.glove.registers import input_v_for_dac_code
from drivers.glove.settings import INTERPHASE_GAP_US, OPAMP_LIMIT_MA, PULSE_TAIL_US, RAIL_V

if TYPE_CHECKING:
    import numpy as np

STEP_US = 0.5
MIN_RATE_HZ = 100_000  # the slowest a trace may sample (drivers.glove.trace)
OPEN_RESISTANCE_OHM = 1e9
OPEN_CAPACITANCE_F = 20e-12
SHORT_RESISTANCE_OHM = 150.0


@dataclass(frozen=True)
class HvConverterModel:
    """DAC input voltage to output voltage: gain ~53, small offset and cubic non-linearity."""

    gain: float = 52.7
    offset_v: float = 1.6
    cubic_v_per_v3: float = -0.018  # odd non-linearity, about 1% at full scale
    rail_v: float = RAIL_V
    slew_v_per_us: float = 8.0

    def output_v(self, dac_code: int) -> float:
        x = input_v_for_dac_code(dac_code)
        v = self.gain * x + self.offset_v + self.cubic_v_per_v3 * x**3
        return max(-self.rail_v, min(self.rail_v, v))


@dataclass(frozen=True)
class ElectrodeLoad:
    """Electrode-skin impedance: resistance in parallel with capacitance."""

    resistance_ohm: float = 22_000.0
    capacitance_f: float = 0.3e-9


@dataclass(frozen=True)
class PulseWave:
    """One electrode's biphasic pulse sampled every STEP_US from its start."""

    voltage_v: np.ndarray
    current_a: np.ndarray
    sense_v: float  # at the end of the first phase's plateau
    sense_a: float
    peak_a: float

    @property
    def duration_us(self) -> float:
        return len(self.voltage_v) * STEP_US


@dataclass(frozen=True)
class PulseSense:
    """What the board's firmware sees of one pulse: the sensed voltage and current at the end
    of the first phase's plateau, and the peak current."""

    sense_v: float
    sense_a: float
    peak_a: float


def _key(
    v_pos: float,
    v_neg: float,
    load: ElectrodeLoad,
    limit_a: float,
    phase_width_us: int,
    slew_v_per_us: float,
    rail_v: float,
) -> tuple[float, float, float, float, float, int, float, float]:
    """The rounded arguments a pulse is cached on."""
    return (
        round(v_pos, 2),
        round(v_neg, 2),
        _round_sig(load.resistance_ohm, 3),
        _round_sig(load.capacitance_f, 3),
        round(min(limit_a, OPAMP_LIMIT_MA / 1000.0), 7),
        int(phase_width_us),
        slew_v_per_us,
        rail_v,
    )


def pulse_wave(
    v_pos: float,
    v_neg: float,
    load: ElectrodeLoad,
    limit_a: float,
    phase_width_us: int,
    slew_v_per_us: float = 8.0,
    rail_v: float = RAIL_V,
) -> PulseWave:
    """The waveform of one pulse (cached on rounded arguments)."""
    return _pulse_wave(*_key(v_pos, v_neg, load, limit_a, phase_width_us, slew_v_per_us, rail_v))


def pulse_sense(
    v_pos: float,
    v_neg: float,
    load: ElectrodeLoad,
    limit_a: float,
    phase_width_us: int,
    slew_v_per_us: float = 8.0,
    rail_v: float = RAIL_V,
) -> PulseSense:
    """What the firmware senses of one pulse: the same samples as ``pulse_wave``, not kept."""
    return _pulse_sense(*_key(v_pos, v_neg, load, limit_a, phase_width_us, slew_v_per_us, rail_v))


def _round_sig(x: float, digits: int) -> float:
    if x == 0:
        return 0.0
    return round(x, digits - 1 - math.floor(math.log10(abs(x))))


def _samples(
    v_pos: float,
    v_neg: float,
    r_ohm: float,
    c_f: float,
    limit_a: float,
    pw_us: int,
    slew_v_per_us: float,
    rail_v: float,
) -> Iterator[tuple[float, float]]:
    """(voltage, current) every STEP_US from the pulse's start."""
    dt_s = STEP_US * 1e-6
    n1 = int(pw_us / STEP_US)
    n_gap = int(INTERPHASE_GAP_US / STEP_US)
    n_tail = int(PULSE_TAIL_US / STEP_US)
    n = 2 * n1 + n_gap + n_tail
    max_dv = slew_v_per_us * STEP_US
    g = 1.0 / r_ohm
    c_dt = c_f / dt_s
    v = 0.0
    for k in range(n):
        if k < n1:
            cmd = v_pos
        elif k < n1 + n_gap:
            cmd = 0.0
        elif k < 2 * n1 + n_gap:
            cmd = v_neg
        else:
            cmd = 0.0
        dv = min(max(cmd - v, -max_dv), max_dv)
        i = (v + dv) * g + c_dt * dv
        if abs(i) > limit_a:
            # The op-amp's current limit: the output voltage can only move as fast as the
            # limited current charges the skin's capacitance.
            i = math.copysign(limit_a, i)
            dv = (i - v * g) / (g + c_dt)
        v_new = v + dv
        if abs(v_new) > rail_v:
            v_new = math.copysign(rail_v, v_new)
            dv = v_new - v
            i = v_new * g + c_dt * dv
        v = v_new
        yield v, i


def _sense_index(pw_us: int) -> int:
    return max(0, int(pw_us / STEP_US) - 1)


# The loads drift with sweat and the intensity ramps, so new pulse shapes keep coming (133 in
# the demo's first minute): a cached sense is three floats, where a cached waveform is about
# 9 KB at a 100 us phase (4096 of them grew the glove service by about 1 MB a minute). The
# waveforms are only computed for a trace.
@lru_cache(maxsize=4096)
def _pulse_sense(
    v_pos: float,
    v_neg: float,
    r_ohm: float,
    c_f: float,
    limit_a: float,
    pw_us: int,
    slew_v_per_us: float,
    rail_v: float,
) -> PulseSense:
    sense_k = _sense_index(pw_us)
    sense_v = sense_a = peak_a = 0.0
    for k, (v, i) in enumerate(
        _samples(v_pos, v_neg, r_ohm, c_f, limit_a, pw_us, slew_v_per_us, rail_v)
    ):
        if k == sense_k:
            sense_v, sense_a = v, i
        peak_a = max(peak_a, abs(i))
    return PulseSense(sense_v, sense_a, peak_a)


@lru_cache(maxsize=4096)
def _pulse_wave(
    v_pos: float,
    v_neg: float,
    r_ohm: float,
    c_f: float,
    limit_a: float,
    pw_us: int,
    slew_v_per_us: float,
    rail_v: float,
) -> PulseWave:
    import numpy as np

    args = (v_pos, v_neg, r_ohm, c_f, limit_a, pw_us, slew_v_per_us, rail_v)
    pairs = list(_samples(*args))
    volts = np.array([v for v, _i in pairs], dtype=float)
    amps = np.array([i for _v, i in pairs], dtype=float)
    volts.flags.writeable = False
    amps.flags.writeable = False
    sense = _pulse_sense(*args)
    return PulseWave(
        voltage_v=volts,
        current_a=amps,
        sense_v=sense.sense_v,
        sense_a=sense.sense_a,
        peak_a=sense.peak_a,
    )
