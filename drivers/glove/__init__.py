"""The electrotactile glove: register map, driver, safety, board simulator, HV identification.

Nothing here touches hardware at import; the driver takes its bus as an argument.
"""

from __future__ import annotations

from drivers.glove.clock import ManualClock, RealClock
from drivers.glove.driver import GloveDriver
from drivers.glove.errors import (
    CalibrationError,
    GloveError,
    GloveFault,
    GloveNotFound,
    StimulationStopped,
)
from drivers.glove.events import (
    CellPresented,
    ElectrodeSecond,
    EmergencyStop,
    FaultEvent,
    FaultKind,
    GloveEvent,
    IntensityChanged,
    Rearmed,
    TelemetrySecond,
)
from drivers.glove.hv_identification import HvCalibration, identify_hv
from drivers.glove.settings import StimulationSettings
from drivers.glove.simulator import GloveSimulator

__all__ = [
    "CalibrationError",
    "CellPresented",
    "ElectrodeSecond",
    "EmergencyStop",
    "FaultEvent",
    "FaultKind",
    "GloveDriver",
    "GloveError",
    "GloveEvent",
    "GloveFault",
    "GloveNotFound",
    "GloveSimulator",
    "HvCalibration",
    "IntensityChanged",
    "ManualClock",
    "RealClock",
    "Rearmed",
    "StimulationSettings",
    "StimulationStopped",
    "TelemetrySecond",
    "identify_hv",
]
