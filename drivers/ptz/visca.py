"""A real Sony VISCA PTZ camera (EVI-D100) over RS-232 with pyserial.

Each command is answered first by an acknowledge (the camera took it into a socket), then by a
completion (it got there), or by an error. Lost replies time out and the command is sent again;
a full command buffer is retried after a pause. Frames come from a separate video source (the
EVI-D100's video output on a capture card), passed in as a callable.
"""

from __future__ import annotations

import importlib.util
import time
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

from drivers.errors import DeviceNotFound, HardwareFault, MissingDriverDependency
from drivers.ptz import visca_protocol as vp
from drivers.ptz.base import PtzCamera, PtzError, PtzPosition


class ViscaError(HardwareFault):
    """The camera answered a VISCA command with an error packet."""

    def __init__(self, code: int, command: str) -> None:
        super().__init__(f"camera refused {command}: {vp.ERRORS.get(code, f'error {code:#04x}')}")
        self.code = code


class SerialPort(Protocol):
    """The part of serial.Serial the driver uses (a test can pass its own)."""

    timeout: float | None

    def write(self, data: bytes) -> int | None: ...

    def read(self, size: int = 1) -> bytes: ...

    def reset_input_buffer(self) -> None: ...

    def close(self) -> None: ...


def open_serial(port: str, baud: int = 9600, timeout_s: float = 0.2) -> SerialPort:
    """Open the RS-232 port the way the EVI-D100 wants it: 9600 8N1, no flow control."""
    if importlib.util.find_spec("serial") is None:
        raise MissingDriverDependency("pyserial is not installed: pip install pyserial")
    import serial

    try:
        s: Any = serial.Serial(port, baud, bytesize=8, parity="N", stopbits=1, timeout=timeout_s)
    except (serial.SerialException, OSError) as exc:
        raise DeviceNotFound(f"cannot open serial port {port}: {exc}") from exc
    return s  # type: ignore[no-any-return]


class ViscaCamera(PtzCamera):
    """The EVI-D100 on a serial port; ``frames`` gives the picture at the current position."""

    name = "visca"

    def __init__(
        self,
        port: SerialPort | str,
        frames: Callable[[], np.ndarray] | None = None,
        address: int = 1,
        reply_timeout_s: float = 1.0,
        move_timeout_s: float = 15.0,
        retries: int = 3,
        busy_pause_s: float = 0.1,
        settle_s: float = 0.3,
    ) -> None:
        self._port: SerialPort = open_serial(port) if isinstance(port, str) else port
        self._frames = frames
        self.address = address
        self.reply_timeout_s = reply_timeout_s
        self.move_timeout_s = move_timeout_s
        self.retries = retries
        self.busy_pause_s = busy_pause_s
        self.settle_s = settle_s
        self.retried = 0  # how many packets had to be sent again (for the log and tests)
        self._buf = b""
        try:
            self._set_up()
        except BaseException:
            self._port.close()
            raise

    @classmethod
    def check(cls) -> bool:
        return importlib.util.find_spec("serial") is not None

    # --- the link ----------------------------------------------------------------------------

    def _set_up(self) -> None:
        """Address the daisy chain, clear the interface, and check a Sony camera answers."""
        self._port.reset_input_buffer()
        self._port.write(vp.ADDRESS_SET)
        reply = self._read_packet(self.reply_timeout_s)
        if reply is None:
            raise DeviceNotFound("no VISCA camera answered on the serial port")
        self._port.write(vp.IF_CLEAR)
        self._read_packet(self.reply_timeout_s)
        data = self._inquire(vp.INQ_VERSION, "version inquiry")
        vendor = (data[0] << 8) | data[1] if len(data) >= 2 else -1
        if vendor != 0x0001:
            raise HardwareFault(f"the camera is not a Sony VISCA camera (vendor {vendor:#06x})")
        self.model = (data[2] << 8) | data[3] if len(data) >= 4 else 0

    def _read_packet(self, timeout_s: float) -> bytes | None:
        deadline = time.monotonic() + timeout_s
        while True:
            end = self._buf.find(bytes([vp.TERMINATOR]))
            if end >= 0:
                packet, self._buf = self._buf[: end + 1], self._buf[end + 1 :]
                return packet
            if time.monotonic() >= deadline:
                return None
            # One byte at a time: read(n) would wait for all n bytes until the port's time-out.
            chunk = self._port.read(1)
            if chunk:
                self._buf += chunk
                waiting = int(getattr(self._port, "in_waiting", 0) or 0)
                if waiting:
                    self._buf += self._port.read(waiting)

    def _next_reply(self, timeout_s: float) -> vp.Reply | None:
        while True:
            packet = self._read_packet(timeout_s)
            if packet is None:
                return None
            try:
                return vp.parse_reply(packet)
            except ValueError:
                continue  # line noise or a half packet after a reset: skip to the next

    def _command(self, packet: bytes, what: str, completion_timeout_s: float) -> None:
        """Send a command, wait for its acknowledge and completion; retry lost replies."""
        for attempt in range(self.retries + 1):
            if attempt:
                self.retried += 1
            self._port.write(packet)
            reply = self._next_reply(self.reply_timeout_s)
            if reply is None:
                continue  # nothing came back: send it again
            if reply.kind == "error":
                if reply.error_code == 0x03:  # buffer full: the camera is busy, wait
                    time.sleep(self.busy_pause_s)
                    continue
                raise ViscaError(reply.error_code, what)
            if reply.kind == "completion":
                return
            done = self._next_reply(completion_timeout_s)
            if done is None:
                raise HardwareFault(f"the camera did not finish {what} in {completion_timeout_s} s")
            if done.kind == "error":
                raise ViscaError(done.error_code, what)
            return
        raise HardwareFault(f"no reply from the camera to {what} after {self.retries + 1} tries")

    def _inquire(self, payload: bytes, what: str) -> bytes:
        packet = vp.encode(self.address, payload)
        for attempt in range(self.retries + 1):
            if attempt:
                self.retried += 1
            self._port.write(packet)
            reply = self._next_reply(self.reply_timeout_s)
            if reply is None:
                continue
            if reply.kind == "error":
                raise ViscaError(reply.error_code, what)
            if reply.kind == "completion":
                return reply.data
        raise HardwareFault(f"no reply from the camera to {what} after {self.retries + 1} tries")

    # --- PtzCamera ---------------------------------------------------------------------------

    def move_to(self, pan_deg: float, tilt_deg: float, zoom: float) -> PtzPosition:
        self.limits.check(pan_deg, tilt_deg, zoom)
        self._command(vp.zoom_direct(self.address, zoom), "zoom", self.move_timeout_s)
        self._command(
            vp.pan_tilt_absolute(
                self.address, pan_deg, tilt_deg, vp.PAN_SPEED_MAX, vp.TILT_SPEED_MAX
            ),
            "pan-tilt",
            self.move_timeout_s,
        )
        if self.settle_s:
            time.sleep(self.settle_s)  # let the head stop shaking before a frame is taken
        return self.position()

    def position(self) -> PtzPosition:
        pt = self._inquire(vp.INQ_PAN_TILT_POSITION, "pan-tilt position inquiry")
        zm = self._inquire(vp.INQ_ZOOM_POSITION, "zoom position inquiry")
        if len(pt) != 8 or len(zm) != 4:
            raise HardwareFault("the camera's position reply has the wrong length")
        return PtzPosition(
            vp.steps_to_pan(vp.from_nibbles(pt[:4])),
            vp.steps_to_tilt(vp.from_nibbles(pt[4:])),
            vp.position_to_zoom(vp.from_nibbles(zm, signed=False)),
        )

    def set_frames(self, frames: Callable[[], np.ndarray]) -> None:
        """Give the camera its video source after the port is open."""
        self._frames = frames

    def capture(self) -> np.ndarray:
        if self._frames is None:
            raise PtzError("no video source for the VISCA camera (give --video DEVICE)")
        return self._frames()

    def close(self) -> None:
        self._port.close()
