"""Register access with SMBus PEC: the only code that turns registers into bus transfers."""

from __future__ import annotations

from collections.abc import Sequence

from drivers.bus import I2CBus
from drivers.glove import registers as R
from drivers.glove.errors import GloveFault
from drivers.glove.pec import read_pec, write_pec


def write_frame(i2c_addr: int, register: int, payload: Sequence[int]) -> list[int]:
    """The block-write data for a register: payload then PEC (what goes to smbus2)."""
    data = [int(b) & 0xFF for b in payload]
    return [*data, write_pec(i2c_addr, register, data)]


class BoardLink:
    """Reads and writes the board's registers through any :class:`drivers.bus.I2CBus`."""

    def __init__(self, bus: I2CBus, address: int = R.DEFAULT_ADDRESS) -> None:
        self.bus = bus
        self.address = address

    def read(self, reg: R.Register) -> list[int]:
        """The register's bytes, PEC checked."""
        try:
            stream = self.bus.read_i2c_block_data(self.address, reg.address, reg.size + 1)
        except OSError as exc:
            raise GloveFault(f"I2C read of {reg.name} failed: {exc}", "i2c") from exc
        stream = [int(b) & 0xFF for b in stream]
        if len(stream) != reg.size + 1:
            raise GloveFault(f"I2C read of {reg.name} returned {len(stream)} bytes", "i2c")
        payload, pec = stream[:-1], stream[-1]
        if read_pec(self.address, reg.address, payload) != pec:
            raise GloveFault(f"PEC mismatch reading {reg.name}", "crc")
        return payload

    def read_values(self, reg: R.Register) -> list[int]:
        return reg.decode(self.read(reg))

    def read_value(self, reg: R.Register) -> int:
        return self.read_values(reg)[0]

    def write_bytes(self, register: int, payload: Sequence[int], name: str = "") -> None:
        frame = write_frame(self.address, register, payload)
        if len(frame) > R.MAX_BLOCK_BYTES:
            raise ValueError(f"write of {len(payload)} bytes exceeds the SMBus block size")
        try:
            self.bus.write_i2c_block_data(self.address, register, frame)
        except OSError as exc:
            what = name or f"0x{register:02X}"
            raise GloveFault(f"I2C write of {what} failed: {exc}", "i2c") from exc

    def write(self, reg: R.Register, *values: int) -> None:
        self.write_bytes(reg.address, reg.encode(values), reg.name)

    def write_amplitudes(self, codes: dict[int, tuple[int, int]]) -> None:
        """Write (phase 1, phase 2) DAC codes of electrodes, contiguous runs in one write each."""
        electrodes = sorted(codes)
        run: list[int] = []
        for e in electrodes:
            if run and (e != run[-1] + 1 or len(run) == R.MAX_AMP_PAIRS_PER_WRITE):
                self._write_amp_run(run, codes)
                run = []
            run.append(e)
        if run:
            self._write_amp_run(run, codes)

    def _write_amp_run(self, run: list[int], codes: dict[int, tuple[int, int]]) -> None:
        values: list[int] = []
        for e in run:
            values.extend(codes[e])
        self.write_bytes(R.AMP.address + 4 * run[0], R.AMP.encode(values), "AMP")
