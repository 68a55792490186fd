"""Typed events the driver sends to its listeners (presenter, TUI, voice, session log)."""

from __future__ import annotations

import enum
from dataclasses import dataclass


class FaultKind(enum.StrEnum):
    OVERCURRENT = "overcurrent"
    OPEN = "open"
    SHORT = "short"
    OVERVOLTAGE = "overvoltage"
    WATCHDOG = "watchdog"
    CRC = "crc"
    CONFIG = "config"
    I2C = "i2c"
    IMPLAUSIBLE = "implausible"
    INTERNAL = "internal"


@dataclass(frozen=True)
class CellPresented:
    t_s: float  # driver clock when the dot mask reached the board
    cell: int
    electrode_mask: int
    duration_s: float | None
    intensity_ma: float  # the ramped target at that moment


@dataclass(frozen=True)
class IntensityChanged:
    t_s: float
    requested_ma: float
    target_ma: float  # after clamping to the limit; reached by a ramp
    limit_ma: float
    reason: str  # "request", "stronger", "weaker", "level", "settings"


@dataclass(frozen=True)
class FaultEvent:
    t_s: float
    kind: FaultKind
    electrode: int | None
    detail: str


@dataclass(frozen=True)
class EmergencyStop:
    t_s: float
    source: str


@dataclass(frozen=True)
class Rearmed:
    t_s: float


@dataclass(frozen=True)
class ElectrodeSecond:
    electrode: int
    pulses: int
    mean_current_ma: float  # mean plateau |current| of the sensed pulses
    max_current_ma: float  # peak |current| the board saw (edges included)
    mean_voltage_v: float
    max_voltage_v: float
    impedance_kohm: float | None  # None when no pulse was sensed


@dataclass(frozen=True)
class TelemetrySecond:
    t_s: float  # start of the second, driver clock
    electrodes: tuple[ElectrodeSecond, ...]  # only electrodes that were pulsed


@dataclass(frozen=True)
class UsageWarning:
    """The glove service: a prolonged-use limit is near (the front end speaks it)."""

    t_s: float
    user: str
    limit: str  # "session" or "daily"
    left_s: float


@dataclass(frozen=True)
class UsageLimitReached:
    """The glove service reached a prolonged-use limit: ramped to zero and stopped."""

    t_s: float
    user: str
    limit: str  # "session" or "daily"


GloveEvent = (
    CellPresented
    | IntensityChanged
    | FaultEvent
    | EmergencyStop
    | Rearmed
    | TelemetrySecond
    | UsageWarning
    | UsageLimitReached
)
