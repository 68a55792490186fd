"""The stimulator board's register map, declared as data (documented in REGISTERS.md).

Multi-byte values are little-endian. Array registers hold one element per electrode (8 slots;
a six-electrode glove uses slots 0-5). Every block write ends with an SMBus PEC byte and every
block read returns the data followed by a PEC byte (see :mod:`drivers.glove.pec`).
"""

from __future__ import annotations

import enum
from collections.abc import Sequence
from dataclasses import dataclass

DEFAULT_ADDRESS = 0x2A
WHO_AM_I_VALUE = 0xE7
FIRMWARE_MAJOR = 1
# Firmware 1.3 added ELECTRODE_LIMIT_UA (each electrode's own clamp); older 1.x boards lack it.
ELECTRODE_LIMITS_SINCE_MINOR = 3
MAX_ELECTRODES = 8
MAX_BLOCK_BYTES = 32  # SMBus block limit, PEC included

ARM_KEY = 0xA5  # ARM accepts exactly this to arm; any other value disarms
FAULT_CLEAR_KEY = 0x5A

DAC_BITS = 16
DAC_MAX_CODE = (1 << DAC_BITS) - 1
DAC_MID_CODE = 1 << (DAC_BITS - 1)  # 0 V at the converter's input
DAC_FULL_SCALE_V = 6.0  # converter input at code 0 is -6 V, at 65536 would be +6 V


@dataclass(frozen=True)
class Register:
    """One register or register array of the board."""

    name: str
    address: int
    width: int  # bytes per element
    access: str  # "r", "w" or "rw"
    count: int = 1  # elements (8 for per-electrode arrays)
    signed: bool = False
    description: str = ""

    @property
    def size(self) -> int:
        return self.width * self.count

    def encode(self, values: Sequence[int]) -> list[int]:
        """Bytes of element values (little-endian)."""
        out: list[int] = []
        for value in values:
            out.extend(int(value).to_bytes(self.width, "little", signed=self.signed))
        return out

    def decode(self, data: Sequence[int]) -> list[int]:
        """Element values of bytes (little-endian)."""
        if len(data) % self.width:
            raise ValueError(f"{self.name}: {len(data)} bytes is not a whole number of elements")
        return [
            int.from_bytes(bytes(data[i : i + self.width]), "little", signed=self.signed)
            for i in range(0, len(data), self.width)
        ]


class Status(enum.IntFlag):
    ARMED = 0x01
    FAULT = 0x02
    PULSING = 0x04
    HV_TEST = 0x08


class FaultFlag(enum.IntFlag):
    OVERCURRENT = 0x0001
    OPEN = 0x0002
    SHORT = 0x0004
    OVERVOLTAGE = 0x0008
    WATCHDOG = 0x0010
    CRC = 0x0020
    CONFIG = 0x0040


class Mode(enum.IntEnum):
    STIMULATE = 0
    HV_TEST = 1


def _r(name: str, address: int, width: int, access: str, **kw: object) -> Register:
    return Register(name, address, width, access, **kw)  # type: ignore[arg-type]


IDENTITY = _r(
    "IDENTITY",
    0x00,
    1,
    "r",
    count=8,
    description="WHO_AM_I (0xE7), FW_MAJOR, FW_MINOR, ELECTRODES (6|8), SERIAL (u32)",
)
WATCHDOG_MS = _r("WATCHDOG_MS", 0x08, 1, "r", description="heartbeat timeout, 100 ms")
ARM = _r("ARM", 0x10, 1, "rw", description="write 0xA5 to arm, anything else disarms")
MODE = _r("MODE", 0x11, 1, "rw", description="0 stimulate, 1 HV test load (electrodes off)")
FAULT_CLEAR = _r("FAULT_CLEAR", 0x12, 1, "w", description="write 0x5A, disarmed, to clear")
HEARTBEAT = _r("HEARTBEAT", 0x13, 1, "w", description="counter; must change every 100 ms")
STATUS = _r("STATUS", 0x14, 1, "r", count=4, description="Status, FaultFlag (u16), fault electrode")
PHASE_WIDTH_US = _r("PHASE_WIDTH_US", 0x20, 2, "rw", description="50-500 us, multiple of 10")
PULSE_RATE_HZ = _r("PULSE_RATE_HZ", 0x22, 2, "rw", description="pulse rate in a burst, 1-1000")
BURST_PULSES = _r("BURST_PULSES", 0x24, 1, "rw", description="pulses per burst, 1-20")
BURST_RATE_HZ = _r("BURST_RATE_HZ", 0x25, 1, "rw", description="bursts per second, 1-100")
CURRENT_LIMIT_UA = _r("CURRENT_LIMIT_UA", 0x26, 2, "rw", description="output clamp, <= 10000")
DOT_MASK = _r("DOT_MASK", 0x30, 1, "rw", description="electrodes to pulse; starts a burst")
HV_DAC = _r("HV_DAC", 0x32, 2, "rw", description="16-bit DAC code in HV test mode")
HV_SENSE_MV = _r("HV_SENSE_MV", 0x34, 4, "r", signed=True, description="test-load millivolts")
AMP = _r(
    "AMP",
    0x40,
    2,
    "w",
    count=16,
    description="per electrode at AMP + 4e: DAC code of phase 1, of phase 2 (<= phase 1)",
)
SENSE_V = _r("SENSE_V", 0x60, 2, "r", count=8, signed=True, description="plateau volts x10")
SENSE_I = _r("SENSE_I", 0x70, 2, "r", count=8, signed=True, description="plateau current uA")
PEAK_I = _r("PEAK_I", 0x80, 2, "r", count=8, description="peak |current| uA; read clears")
PULSE_COUNT = _r("PULSE_COUNT", 0x90, 2, "r", count=8, description="pulses delivered (wraps)")
ELECTRODE_LIMIT_UA = _r(
    "ELECTRODE_LIMIT_UA",
    0xA0,
    2,
    "rw",
    count=8,
    description="per electrode at 0xA0 + 2e: its own clamp, uA (<= 10000); held, not a fault",
)

REGISTERS: tuple[Register, ...] = (
    IDENTITY,
    WATCHDOG_MS,
    ARM,
    MODE,
    FAULT_CLEAR,
    HEARTBEAT,
    STATUS,
    PHASE_WIDTH_US,
    PULSE_RATE_HZ,
    BURST_PULSES,
    BURST_RATE_HZ,
    CURRENT_LIMIT_UA,
    DOT_MASK,
    HV_DAC,
    HV_SENSE_MV,
    AMP,
    SENSE_V,
    SENSE_I,
    PEAK_I,
    PULSE_COUNT,
    ELECTRODE_LIMIT_UA,
)
BY_ADDRESS = {r.address: r for r in REGISTERS}
BY_NAME = {r.name: r for r in REGISTERS}


def dac_code_for_input_v(input_v: float) -> int:
    """The DAC code nearest a converter input voltage, clipped to the DAC's range."""
    code = round(DAC_MID_CODE + input_v / DAC_FULL_SCALE_V * DAC_MID_CODE)
    return max(0, min(DAC_MAX_CODE, code))


def input_v_for_dac_code(code: int) -> float:
    """The converter input voltage a DAC code produces."""
    return (code - DAC_MID_CODE) / DAC_MID_CODE * DAC_FULL_SCALE_V


MAX_AMP_PAIRS_PER_WRITE = (MAX_BLOCK_BYTES - 1) // 4  # 7 electrodes' (phase 1, phase 2) codes
NO_ELECTRODE = 0xFF


@dataclass(frozen=True)
class Identity:
    who_am_i: int
    fw_major: int
    fw_minor: int
    electrodes: int
    serial: int

    @property
    def serial_text(self) -> str:
        return f"FE-{self.serial:08X}"


def parse_identity(data: Sequence[int]) -> Identity:
    return Identity(
        who_am_i=data[0],
        fw_major=data[1],
        fw_minor=data[2],
        electrodes=data[3],
        serial=int.from_bytes(bytes(data[4:8]), "little"),
    )


def identity_bytes(identity: Identity) -> list[int]:
    return [
        identity.who_am_i,
        identity.fw_major,
        identity.fw_minor,
        identity.electrodes,
        *identity.serial.to_bytes(4, "little"),
    ]


@dataclass(frozen=True)
class BoardStatus:
    status: Status
    faults: FaultFlag
    fault_electrode: int | None


def parse_status(data: Sequence[int]) -> BoardStatus:
    electrode = data[3]
    return BoardStatus(
        status=Status(data[0] & 0x0F),
        faults=FaultFlag(int.from_bytes(bytes(data[1:3]), "little") & 0x7F),
        fault_electrode=None if electrode == NO_ELECTRODE else electrode,
    )
