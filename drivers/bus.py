"""The I2C bus as drivers see it: the part of ``smbus2.SMBus`` they use, as a Protocol.

Drivers take a bus as an argument, so the real ``smbus2.SMBus(n)``, a board simulator and a
test's fake bus are interchangeable. Nothing here touches hardware at import.
"""

from __future__ import annotations

import glob
from collections.abc import Sequence
from typing import Protocol, runtime_checkable

from drivers.errors import DeviceNotFound, MissingDriverDependency


@runtime_checkable
class I2CBus(Protocol):
    """What ``smbus2.SMBus`` offers and Finger-Eye's drivers use."""

    def read_byte_data(self, i2c_addr: int, register: int, force: bool | None = None) -> int: ...

    def write_byte_data(
        self, i2c_addr: int, register: int, value: int, force: bool | None = None
    ) -> None: ...

    def read_i2c_block_data(
        self, i2c_addr: int, register: int, length: int, force: bool | None = None
    ) -> list[int]: ...

    def write_i2c_block_data(
        self, i2c_addr: int, register: int, data: Sequence[int], force: bool | None = None
    ) -> None: ...

    def write_byte(self, i2c_addr: int, value: int, force: bool | None = None) -> None: ...

    def close(self) -> None: ...


def available_buses() -> list[int]:
    """Numbers of the I2C buses this machine has (/dev/i2c-N)."""
    found = []
    for path in glob.glob("/dev/i2c-*"):
        suffix = path.rsplit("-", 1)[-1]
        if suffix.isdigit():
            found.append(int(suffix))
    return sorted(found)


def open_bus(number: int) -> I2CBus:
    """Open a real I2C bus through smbus2."""
    try:
        import smbus2
    except ImportError as exc:
        raise MissingDriverDependency("smbus2 is not installed") from exc
    if number not in available_buses():
        raise DeviceNotFound(f"no I2C bus {number} (/dev/i2c-{number} does not exist)")
    bus: I2CBus = smbus2.SMBus(number)
    return bus
