"""Exceptions of the device drivers (glove, speech, braille displays, cameras)."""

from __future__ import annotations


class DriverError(Exception):
    """Root of every driver error."""


class MissingDriverDependency(DriverError):
    """A library or program a driver needs is not installed."""


class HardwareFault(DriverError):
    """The device answered wrongly, not at all, or reported a fault."""


class DeviceNotFound(HardwareFault):
    """No device at the given bus, port or index."""
