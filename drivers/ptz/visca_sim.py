"""A simulated EVI-D100 answering VISCA on a pseudo-terminal, for tests and demos.

It parses what the driver sends, moves at a speed (scaled down so tests stay quick), answers with
acknowledge, completion, inquiry and error packets, and can be told to lose replies, report a
full buffer or stall, so the driver's time-outs and retries are exercised against real bytes.
"""

from __future__ import annotations

import contextlib
import os
import select
import threading
import time
import tty
from dataclasses import dataclass, field

from drivers.ptz import visca_protocol as vp

PAN_RANGE_STEPS = (-0x05A0, 0x05A0)
TILT_RANGE_STEPS = (-0x0168, 0x0168)


@dataclass
class SimFaults:
    drop_replies: int = 0  # the next N commands get no answer at all
    buffer_full: int = 0  # the next N commands are answered "command buffer full"
    stall: bool = False  # acknowledge moves but never complete them


@dataclass
class SimState:
    pan_steps: int = 0
    tilt_steps: int = 0
    zoom_position: int = 0
    received: list[bytes] = field(default_factory=list)
    moves: int = 0


class SimulatedViscaCamera:
    """Opens a pty; ``port`` is the path the driver opens (like /dev/ttyUSB0)."""

    def __init__(self, seconds_per_degree: float = 0.0005) -> None:
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        self.port = os.ttyname(self._slave)
        self.state = SimState()
        self.faults = SimFaults()
        self.seconds_per_degree = seconds_per_degree
        self.address = 1
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._serve, name="visca-sim", daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        for fd in (self._master, self._slave):
            with contextlib.suppress(OSError):
                os.close(fd)

    def __enter__(self) -> SimulatedViscaCamera:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- serving -----------------------------------------------------------------------------

    def _send(self, data: bytes) -> None:
        os.write(self._master, data)

    def _serve(self) -> None:
        buf = b""
        while not self._stop.is_set():
            ready, _, _ = select.select([self._master], [], [], 0.05)
            if not ready:
                continue
            try:
                chunk = os.read(self._master, 64)
            except OSError:
                return
            buf += chunk
            while (end := buf.find(bytes([vp.TERMINATOR]))) >= 0:
                packet, buf = buf[: end + 1], buf[end + 1 :]
                with self._lock:
                    self.state.received.append(packet)
                self._handle(packet)

    def _handle(self, packet: bytes) -> None:
        if packet == vp.ADDRESS_SET:
            self._send(bytes([vp.BROADCAST, 0x30, 0x02, vp.TERMINATOR]))
            return
        if packet == vp.IF_CLEAR:
            self._send(vp.IF_CLEAR)
            return
        if packet[0] != 0x80 | self.address:
            return  # for another camera on the chain
        head = vp.reply_header(self.address)
        if self.faults.drop_replies > 0:
            self.faults.drop_replies -= 1
            return
        body = packet[1:-1]
        if body[:1] == b"\x09":
            self._inquiry(head, body)
            return
        if self.faults.buffer_full > 0:
            self.faults.buffer_full -= 1
            self._send(bytes([head, 0x60, 0x03, vp.TERMINATOR]))
            return
        if body[:3] == vp.CMD_PAN_TILT_ABSOLUTE and len(body) == 13:
            pan = vp.from_nibbles(body[5:9])
            tilt = vp.from_nibbles(body[9:13])
            ok = PAN_RANGE_STEPS[0] <= pan <= PAN_RANGE_STEPS[1]
            ok &= TILT_RANGE_STEPS[0] <= tilt <= TILT_RANGE_STEPS[1]
            ok &= 1 <= body[3] <= vp.PAN_SPEED_MAX and 1 <= body[4] <= vp.TILT_SPEED_MAX
            if not ok:
                self._send(bytes([head, 0x60, 0x02, vp.TERMINATOR]))
                return
            degrees = max(
                abs(vp.steps_to_pan(pan - self.state.pan_steps)),
                abs(vp.steps_to_tilt(tilt - self.state.tilt_steps)),
            )
            self._move(head, degrees, pan=pan, tilt=tilt)
            return
        if body[:3] == vp.CMD_ZOOM_DIRECT and len(body) == 7:
            zoom = vp.from_nibbles(body[3:7], signed=False)
            if not 0 <= zoom <= vp.ZOOM_MAX_POSITION:
                self._send(bytes([head, 0x60, 0x02, vp.TERMINATOR]))
                return
            self._move(head, 5.0 * abs(zoom - self.state.zoom_position) / 0x4000, zoom=zoom)
            return
        self._send(bytes([head, 0x60, 0x02, vp.TERMINATOR]))

    def _move(self, head: int, degrees: float, **target: int) -> None:
        self._send(bytes([head, 0x41, vp.TERMINATOR]))
        if self.faults.stall:
            return
        time.sleep(degrees * self.seconds_per_degree)
        with self._lock:
            if "pan" in target:
                self.state.pan_steps, self.state.tilt_steps = target["pan"], target["tilt"]
            if "zoom" in target:
                self.state.zoom_position = target["zoom"]
            self.state.moves += 1
        self._send(bytes([head, 0x51, vp.TERMINATOR]))

    def _inquiry(self, head: int, body: bytes) -> None:
        s = self.state
        if body == vp.INQ_PAN_TILT_POSITION:
            data = vp.nibbles(s.pan_steps) + vp.nibbles(s.tilt_steps)
        elif body == vp.INQ_ZOOM_POSITION:
            data = vp.nibbles(s.zoom_position)
        elif body == vp.INQ_VERSION:
            data = bytes([0x00, 0x01, 0x04, 0x0E, 0x01, 0x00, 0x02])  # Sony, model, ROM, sockets
        else:
            self._send(bytes([head, 0x60, 0x02, vp.TERMINATOR]))
            return
        self._send(bytes([head, 0x50]) + data + bytes([vp.TERMINATOR]))
