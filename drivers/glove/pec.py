"""CRC-8 as SMBus Packet Error Checking computes it (polynomial x^8 + x^2 + x + 1, init 0)."""

from __future__ import annotations

from collections.abc import Iterable

POLYNOMIAL = 0x07


def _table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = ((crc << 1) ^ POLYNOMIAL) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
        table.append(crc)
    return tuple(table)


_TABLE = _table()


def crc8(data: Iterable[int]) -> int:
    """SMBus PEC of a byte sequence (every byte on the wire, address bytes included)."""
    crc = 0
    for byte in data:
        crc = _TABLE[crc ^ (byte & 0xFF)]
    return crc


def write_pec(i2c_addr: int, register: int, payload: Iterable[int]) -> int:
    """PEC of a block write: address+W, register, payload."""
    return crc8([(i2c_addr << 1) & 0xFE, register, *payload])


def read_pec(i2c_addr: int, register: int, payload: Iterable[int]) -> int:
    """PEC of a block read: address+W, register, address+R (repeated start), payload."""
    return crc8([(i2c_addr << 1) & 0xFE, register, ((i2c_addr << 1) | 1) & 0xFF, *payload])
