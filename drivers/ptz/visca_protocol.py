"""Sony VISCA packets for the EVI-D100, declared as data: commands, inquiries, replies, units.

A packet is a header byte (0x80 + camera address for commands; 0x80 | address << 4 for
replies), a payload and the terminator 0xFF. Numbers travel as nibbles (0x0p 0x0q 0x0r 0x0s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

TERMINATOR = 0xFF
BROADCAST = 0x88

ADDRESS_SET = bytes([BROADCAST, 0x30, 0x01, TERMINATOR])
IF_CLEAR = bytes([BROADCAST, 0x01, 0x00, 0x01, TERMINATOR])

# Payloads after the header byte (the terminator is added by encode()).
CMD_PAN_TILT_ABSOLUTE = bytes([0x01, 0x06, 0x02])  # + speeds VV WW, pan 4 nibbles, tilt 4
CMD_ZOOM_DIRECT = bytes([0x01, 0x04, 0x47])  # + zoom position 4 nibbles
INQ_PAN_TILT_POSITION = bytes([0x09, 0x06, 0x12])
INQ_ZOOM_POSITION = bytes([0x09, 0x04, 0x47])
INQ_VERSION = bytes([0x09, 0x00, 0x02])

# EVI-D100 (technical manual, command list): pan FA60h (-100 deg) .. 05A0h (+100 deg), tilt
# FE98h (-25 deg) .. 0168h (+25 deg): 14.4 steps a degree both ways. Zoom 0000h (wide) to
# 4000h (10x optical).
PAN_STEPS_PER_DEG = 14.4
TILT_STEPS_PER_DEG = 14.4
ZOOM_MAX_POSITION = 0x4000
OPTICAL_ZOOM = 10.0
PAN_SPEED_MAX = 0x18
TILT_SPEED_MAX = 0x14

ERRORS: dict[int, str] = {
    0x01: "message length error",
    0x02: "syntax error (a value out of range?)",
    0x03: "command buffer full",
    0x04: "command cancelled",
    0x05: "no socket to cancel",
    0x41: "command not executable now",
}


def nibbles(value: int, count: int = 4) -> bytes:
    """A 16-bit two's-complement value as ``count`` nibble bytes, most significant first."""
    v = value & ((1 << (4 * count)) - 1)
    return bytes((v >> (4 * (count - 1 - i))) & 0x0F for i in range(count))


def from_nibbles(data: bytes, signed: bool = True) -> int:
    v = 0
    for b in data:
        v = (v << 4) | (b & 0x0F)
    bits = 4 * len(data)
    if signed and v >= 1 << (bits - 1):
        v -= 1 << bits
    return v


def encode(address: int, payload: bytes) -> bytes:
    if not 1 <= address <= 7:
        raise ValueError(f"VISCA camera address {address} is outside 1..7")
    return bytes([0x80 | address]) + payload + bytes([TERMINATOR])


def reply_header(address: int) -> int:
    """The first byte of a reply from the camera at ``address`` (0x90 for camera 1)."""
    return 0x80 | (address << 4)


def pan_to_steps(pan_deg: float) -> int:
    return round(pan_deg * PAN_STEPS_PER_DEG)


def tilt_to_steps(tilt_deg: float) -> int:
    return round(tilt_deg * TILT_STEPS_PER_DEG)


def steps_to_pan(steps: int) -> float:
    return steps / PAN_STEPS_PER_DEG


def steps_to_tilt(steps: int) -> float:
    return steps / TILT_STEPS_PER_DEG


def zoom_to_position(zoom: float) -> int:
    """Magnification to the lens position. The EVI-D100's lens is close to logarithmic in
    its position; measure a unit's own table if the aim must be exact (H1 is measured anyway)."""
    z = min(max(zoom, 1.0), OPTICAL_ZOOM)
    return round(ZOOM_MAX_POSITION * math.log(z) / math.log(OPTICAL_ZOOM))


def position_to_zoom(position: int) -> float:
    p = min(max(position, 0), ZOOM_MAX_POSITION)
    return float(OPTICAL_ZOOM ** (p / ZOOM_MAX_POSITION))


def pan_tilt_absolute(
    address: int, pan_deg: float, tilt_deg: float, pan_speed: int, tilt_speed: int
) -> bytes:
    return encode(
        address,
        CMD_PAN_TILT_ABSOLUTE
        + bytes([pan_speed, tilt_speed])
        + nibbles(pan_to_steps(pan_deg))
        + nibbles(tilt_to_steps(tilt_deg)),
    )


def zoom_direct(address: int, zoom: float) -> bytes:
    return encode(address, CMD_ZOOM_DIRECT + nibbles(zoom_to_position(zoom)))


@dataclass(frozen=True)
class Reply:
    """One reply packet: ``kind`` is 'ack', 'completion', 'error' or 'address'."""

    kind: str
    socket: int
    data: bytes  # completion payload (inquiry answers) or the error code byte

    @property
    def error_code(self) -> int:
        return self.data[0] if self.kind == "error" and self.data else 0


def parse_reply(packet: bytes) -> Reply:
    """Parse one packet ending in 0xFF; raises ValueError for anything that is not a reply."""
    if len(packet) < 3 or packet[-1] != TERMINATOR or not packet[0] & 0x80:
        raise ValueError(f"not a VISCA reply: {packet.hex(' ')}")
    if packet[0] == BROADCAST and packet[1] == 0x30:
        return Reply("address", 0, packet[2:-1])
    if packet[0] == BROADCAST and packet[1] == 0x01:
        return Reply("completion", 0, b"")  # IF_Clear echoed back
    kind_nibble, socket = packet[1] >> 4, packet[1] & 0x0F
    body = packet[2:-1]
    if kind_nibble == 0x4:
        return Reply("ack", socket, body)
    if kind_nibble == 0x5:
        return Reply("completion", socket, body)
    if kind_nibble == 0x6:
        return Reply("error", socket, body)
    raise ValueError(f"unknown VISCA reply: {packet.hex(' ')}")
