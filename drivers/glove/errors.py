"""Exceptions of the glove driver; every one is a :class:`drivers.errors.DriverError`."""

from __future__ import annotations

from drivers.errors import DeviceNotFound, DriverError, HardwareFault


class GloveError(DriverError):
    """Root of the glove driver's errors."""


class GloveNotFound(GloveError, DeviceNotFound):
    """No stimulator board answered, or it is not one this driver knows (identity, version)."""


class GloveFault(GloveError, HardwareFault):
    """The board or the bus failed (I2C error, PEC mismatch, a fault flag)."""

    def __init__(self, message: str, kind: str = "i2c") -> None:
        super().__init__(message)
        self.kind = kind  # a FaultKind value


class StimulationStopped(GloveError):
    """Output is latched at zero after a fault or an emergency stop; call ``rearm()``."""


class CalibrationError(GloveError):
    """The HV converter identification failed or gave an implausible line."""
