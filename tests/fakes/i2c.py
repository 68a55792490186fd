"""Fake I2C buses for driver tests: a recorder around any bus, and a plain register array."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from drivers.bus import I2CBus
from drivers.glove.pec import read_pec


@dataclass(frozen=True)
class Transfer:
    op: str  # "write" or "read"
    address: int
    register: int
    data: tuple[int, ...]  # bytes written, or bytes returned


class RecordingBus:
    """Passes every call to an inner bus and records the transfers (what went on the wire)."""

    def __init__(self, inner: I2CBus) -> None:
        self.inner = inner
        self.transfers: list[Transfer] = []

    def writes(self, register: int | None = None) -> list[tuple[int, ...]]:
        return [
            t.data
            for t in self.transfers
            if t.op == "write" and (register is None or t.register == register)
        ]

    def read_byte_data(self, i2c_addr: int, register: int, force: bool | None = None) -> int:
        value = self.inner.read_byte_data(i2c_addr, register)
        self.transfers.append(Transfer("read", i2c_addr, register, (value,)))
        return value

    def write_byte_data(
        self, i2c_addr: int, register: int, value: int, force: bool | None = None
    ) -> None:
        self.transfers.append(Transfer("write", i2c_addr, register, (value,)))
        self.inner.write_byte_data(i2c_addr, register, value)

    def read_i2c_block_data(
        self, i2c_addr: int, register: int, length: int, force: bool | None = None
    ) -> list[int]:
        data = self.inner.read_i2c_block_data(i2c_addr, register, length)
        self.transfers.append(Transfer("read", i2c_addr, register, tuple(data)))
        return data

    def write_i2c_block_data(
        self, i2c_addr: int, register: int, data: Sequence[int], force: bool | None = None
    ) -> None:
        self.transfers.append(Transfer("write", i2c_addr, register, tuple(data)))
        self.inner.write_i2c_block_data(i2c_addr, register, data)

    def write_byte(self, i2c_addr: int, value: int, force: bool | None = None) -> None:
        self.inner.write_byte(i2c_addr, value)

    def close(self) -> None:
        self.inner.close()


@dataclass
class RegisterArrayBus:
    """A 256-byte register array at one address; reads append a PEC (optionally a wrong one)."""

    address: int
    registers: bytearray = field(default_factory=lambda: bytearray(256))
    corrupt_reads: bool = False
    written: list[tuple[int, tuple[int, ...]]] = field(default_factory=list)
    closed: bool = False

    def _check(self, i2c_addr: int) -> None:
        if i2c_addr != self.address:
            raise OSError(6, f"no device at 0x{i2c_addr:02X}")

    def read_byte_data(self, i2c_addr: int, register: int, force: bool | None = None) -> int:
        self._check(i2c_addr)
        return self.registers[register]

    def write_byte_data(
        self, i2c_addr: int, register: int, value: int, force: bool | None = None
    ) -> None:
        self._check(i2c_addr)
        self.registers[register] = value & 0xFF

    def read_i2c_block_data(
        self, i2c_addr: int, register: int, length: int, force: bool | None = None
    ) -> list[int]:
        self._check(i2c_addr)
        payload = list(self.registers[register : register + length - 1])
        pec = read_pec(i2c_addr, register, payload)
        return [*payload, pec ^ 0x01 if self.corrupt_reads else pec]

    def write_i2c_block_data(
        self, i2c_addr: int, register: int, data: Sequence[int], force: bool | None = None
    ) -> None:
        self._check(i2c_addr)
        self.written.append((register, tuple(data)))
        payload = list(data)[:-1]  # the last byte is the PEC
        self.registers[register : register + len(payload)] = bytes(payload)

    def write_byte(self, i2c_addr: int, value: int, force: bool | None = None) -> None:
        self._check(i2c_addr)

    def close(self) -> None:
        self.closed = True
