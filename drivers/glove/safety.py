"""The driver's safety rules as pure functions: limits, ramps, plausibility, fault mapping."""

from __future__ import annotations

from drivers.glove import registers as R
from drivers.glove.events import FaultKind
from drivers.glove.settings import MAX_COMMAND_V, MAX_RAMP_MA_PER_S, OPAMP_LIMIT_MA, RAIL_V

MIN_IMPEDANCE_OHM = 1_000.0  # below this an electrode is shorted
MAX_IMPEDANCE_OHM = 2_000_000.0
PROBE_IMPEDANCE_OHM = 5_000.0  # a low guess: a wrong guess gives too little current, not too much
IMPLAUSIBLE_MARGIN = 1.05
# Below this plateau voltage the converter's residual error (calibration, one DAC step) exceeds
# 1% of the phase, so such pulses could not be charge-balanced; they are imperceptible anyway.
MIN_PULSE_V = 5.0
# An electrode asked for less than this is not pulsed: far below any perception threshold, and
# the board's fault checks need a clamp of at least 20 uA to tell a short.
MIN_PULSE_MA = 0.05
# The impedance probe: one pulse per electrode at open (and on request), 12 V, held by the
# board's electrode limit at 0.25 mA (a sensing pulse, below any perception threshold).
PROBE_V = 12.0
PROBE_MAX_MA = 0.25
# An electrode whose impedance is unknown is first pulsed (at MIN_PULSE_V, to learn it) once its
# level reaches what a typical 20 kOhm fingertip would need for MIN_PULSE_V: below that a known
# electrode would not be pulsed either.
LEARN_MIN_MA = MIN_PULSE_V / 20_000.0 * 1000.0

_FLAG_KINDS = (
    (R.FaultFlag.SHORT, FaultKind.SHORT),
    (R.FaultFlag.OVERCURRENT, FaultKind.OVERCURRENT),
    (R.FaultFlag.OPEN, FaultKind.OPEN),
    (R.FaultFlag.OVERVOLTAGE, FaultKind.OVERVOLTAGE),
    (R.FaultFlag.WATCHDOG, FaultKind.WATCHDOG),
    (R.FaultFlag.CRC, FaultKind.CRC),
    (R.FaultFlag.CONFIG, FaultKind.CONFIG),
)


def fault_kind(flags: R.FaultFlag) -> FaultKind:
    """The most specific kind among a board's fault flags."""
    for flag, kind in _FLAG_KINDS:
        if flags & flag:
            return kind
    return FaultKind.INTERNAL


def ramp_toward(level_ma: float, target_ma: float, elapsed_s: float) -> float:
    """One ramp step toward the target (MAX_RAMP_MA_PER_S)."""
    step = MAX_RAMP_MA_PER_S * max(0.0, elapsed_s)
    if target_ma > level_ma:
        return min(target_ma, level_ma + step)
    return max(target_ma, level_ma - step)


def electrode_level_ma(level_ma: float, wanted_ma: float, elapsed_s: float) -> float:
    """An electrode's ramped level: down to ``wanted_ma`` at once, up by the ramp at most.

    ``wanted_ma`` is the ramped intensity times the electrode's gain, so with a steady gain the
    electrode follows the intensity's own ramp; a raised gain ramps, a lowered one is immediate.
    """
    return max(0.0, min(wanted_ma, level_ma + MAX_RAMP_MA_PER_S * max(0.0, elapsed_s)))


def plateau_voltage_v(current_ma: float, impedance_ohm: float) -> float:
    """The voltage that drives ``current_ma`` through ``impedance_ohm``, below the rails."""
    return max(0.0, min(MAX_COMMAND_V, current_ma / 1000.0 * impedance_ohm))


def implausible_reading(
    sense_v: float, sense_ma: float, peak_ma: float, limit_ma: float
) -> str | None:
    """Why a sensed pulse cannot be right, or None. Sensors that lie must stop stimulation."""
    if abs(sense_v) > RAIL_V * IMPLAUSIBLE_MARGIN:
        return f"sensed {sense_v:.1f} V is beyond the ±{RAIL_V:.0f} V rails"
    hard_ma = min(OPAMP_LIMIT_MA, limit_ma) * IMPLAUSIBLE_MARGIN + 0.02
    if abs(sense_ma) > hard_ma or peak_ma > hard_ma:
        return f"sensed {max(abs(sense_ma), peak_ma):.2f} mA is above the {limit_ma:.2f} mA clamp"
    if abs(sense_v) > 5.0 and abs(sense_ma) > 0.05 and (sense_v > 0) != (sense_ma > 0):
        return "sensed voltage and current have opposite signs"
    return None
