"""The stimulation settings the driver enforces (filled from a profile; defaults are safe)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from drivers.glove.errors import GloveError

OPAMP_LIMIT_MA = 10.0  # the HV op-amp's absolute maximum output current
RAIL_V = 300.0  # the converter's rails
MAX_COMMAND_V = 295.0  # commanded plateau voltages stay below the rails
# Intensity changes at most 0.5 mA per 100 ms: 4 mA/s leaves room for the 20 ms heartbeat tick
# at which the ramp advances, so no 100 ms window on the electrodes sees more than 0.5 mA.
MAX_RAMP_MA_PER_S = 4.0
PHASE_WIDTH_RANGE_US = (50, 500)
PHASE_WIDTH_STEP_US = 10  # the board's pulse timer ticks every 10 us
INTERPHASE_GAP_US = 40  # zero-volt gap between the phases: the converter settles to 0 V
PULSE_TAIL_US = 40  # settling after the second phase before the next electrode's pulse


class SettingsError(GloveError, ValueError):
    """A stimulation setting is out of its allowed range."""


@dataclass(frozen=True)
class StimulationSettings:
    """What one user may receive; the driver never exceeds any of these.

    A Kaczmarek et al. (1992) style default: 6 pulses at 350 Hz in bursts at 15 Hz.
    """

    profile_intensity_ma: float = 2.0  # the user's comfortable intensity (a ceiling too)
    clinician_ceiling_ma: float = 6.0  # the clinician's maximum for this user
    phase_width_us: int = 100
    pulse_rate_hz: int = 350
    burst_pulses: int = 6
    burst_rate_hz: int = 15
    charge_per_phase_limit_uc: float = 2.0
    electrode_area_mm2: float = 1.77  # a 1.5 mm dot
    current_density_limit_ma_per_mm2: float = 5.0
    # One gain 0-1 per electrode (the profile's): electrode k gets the intensity x gain[k], a
    # gain of 0 never stimulates. None: every electrode at the full intensity.
    electrode_gains: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        lo, hi = PHASE_WIDTH_RANGE_US
        if not lo <= self.phase_width_us <= hi or self.phase_width_us % PHASE_WIDTH_STEP_US:
            raise SettingsError(
                f"phase width {self.phase_width_us} us must be {lo}-{hi} us in steps of "
                f"{PHASE_WIDTH_STEP_US} us"
            )
        _check_range("profile intensity", self.profile_intensity_ma, 0.0, OPAMP_LIMIT_MA, "mA")
        _check_range("clinician ceiling", self.clinician_ceiling_ma, 0.0, OPAMP_LIMIT_MA, "mA")
        _check_range("pulse rate", self.pulse_rate_hz, 1, 1000, "Hz")
        _check_range("pulses per burst", self.burst_pulses, 1, 20, "")
        _check_range("burst rate", self.burst_rate_hz, 1, 100, "Hz")
        _check_range("charge per phase limit", self.charge_per_phase_limit_uc, 0.01, 10.0, "uC")
        _check_range("electrode area", self.electrode_area_mm2, 0.1, 100.0, "mm2")
        _check_range(
            "current density limit", self.current_density_limit_ma_per_mm2, 0.1, 100.0, "mA/mm2"
        )
        if self.electrode_gains is not None:
            object.__setattr__(self, "electrode_gains", _checked_gains(self.electrode_gains))

    def gains_for(self, electrodes: int) -> tuple[float, ...]:
        """The gain of each of a glove's electrodes (all 1 when the settings have none).

        Raises ``SettingsError`` when the gains are for another number of electrodes.
        """
        if self.electrode_gains is None:
            return (1.0,) * electrodes
        if len(self.electrode_gains) != electrodes:
            raise SettingsError(
                f"{len(self.electrode_gains)} electrode gains for a glove with {electrodes}"
                " electrodes"
            )
        return self.electrode_gains

    def electrode_limit_ma(self, electrode: int, electrodes: int) -> float:
        """The most current one electrode may carry: the limit times its gain."""
        return self.max_current_ma * self.gains_for(electrodes)[electrode]

    @property
    def max_current_ma(self) -> float:
        """The most current any phase may carry: the smallest of every limit."""
        by_charge_ma = self.charge_per_phase_limit_uc / self.phase_width_us * 1000.0
        by_density_ma = self.current_density_limit_ma_per_mm2 * self.electrode_area_mm2
        return min(
            self.profile_intensity_ma,
            self.clinician_ceiling_ma,
            OPAMP_LIMIT_MA,
            by_charge_ma,
            by_density_ma,
        )

    @property
    def pulse_length_us(self) -> int:
        """One electrode's biphasic pulse, settling included."""
        return 2 * self.phase_width_us + INTERPHASE_GAP_US + PULSE_TAIL_US


def _checked_gains(gains: object) -> tuple[float, ...]:
    if isinstance(gains, str) or not isinstance(gains, tuple | list):
        raise SettingsError("electrode gains must be a list of numbers")
    if len(gains) not in (6, 8):
        raise SettingsError(f"electrode gains need 6 or 8 values, not {len(gains)}")
    out = []
    for k, gain in enumerate(gains, start=1):
        if isinstance(gain, bool) or not isinstance(gain, int | float) or not math.isfinite(gain):
            raise SettingsError(f"electrode {k} gain must be a number, not {gain!r}")
        if not 0.0 <= gain <= 1.0:
            raise SettingsError(f"electrode {k} gain {gain:g} is outside 0-1")
        out.append(float(gain))
    return tuple(out)


def _check_range(what: str, value: float, lo: float, hi: float, unit: str) -> None:
    if not lo <= value <= hi:
        raise SettingsError(f"{what} {value} {unit} is outside {lo}-{hi} {unit}".rstrip())
