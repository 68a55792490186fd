"""The board simulator in a process of its own, reached over a Unix socket as an I2C bus.

With the simulator inside the glove service, killing the service kills the board too; with the
board here, the service's death is what a real board sees: heartbeats stop and its watchdog
disarms it, on the board's own record (its trace). The glove service's ``--sim-board PATH``
uses :class:`RemoteBus`; tests and benchmarks ask this process for the trace and the heartbeat
gaps.

Run: ``python -m drivers.glove.sim_board --socket PATH``
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import json
import os
import socket
import sys
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from drivers.glove import protocol as P
from drivers.glove.errors import GloveError
from drivers.glove.physics import MIN_RATE_HZ
from drivers.glove.simulator import GloveSimulator

BUS_METHODS = frozenset(
    {
        "read_byte_data",
        "write_byte_data",
        "read_i2c_block_data",
        "write_i2c_block_data",
        "write_byte",
    }
)


def trace_summary(
    sim: GloveSimulator,
    t0_s: float,
    t1_s: float,
    rate_hz: int = MIN_RATE_HZ,
    path: str | None = None,
    origin_s: float | None = None,
) -> dict[str, Any]:
    """The simulator's own record of a window: peaks per electrode (and the CSV at ``path``)."""
    # Rendering a trace needs NumPy: imported only when a client asks for one.
    from drivers.glove.trace import render_trace, write_trace_csv

    by_electrode = [0.0] * sim.electrodes
    max_v = 0.0
    t = t0_s
    while t < t1_s:  # in chunks: a long window never needs its whole trace in memory
        trace = render_trace(sim, t, min(t1_s, t + 0.5), rate_hz)
        if trace.current_ma.size:
            for k, e in enumerate(trace.electrodes):
                by_electrode[e] = max(by_electrode[e], float(abs(trace.current_ma[k]).max()))
            max_v = max(max_v, float(abs(trace.voltage_v).max()))
        t += 0.5
    doc: dict[str, Any] = {
        "rate_hz": rate_hz,
        "max_abs_current_ma": max(by_electrode),
        "max_abs_current_ma_by_electrode": by_electrode,
        "max_abs_voltage_v": max_v,
    }
    if path:
        origin = t0_s if origin_s is None else origin_s
        doc["rows"] = write_trace_csv(sim, path, t0_s, t1_s, rate_hz, origin_s=origin)
    return doc


def pulse_starts(sim: GloveSimulator, t0_s: float, t1_s: float) -> list[float]:
    """When each pulse in [t0_s, t1_s) began (seconds, the monotonic clock)."""
    return [r.start_us / 1e6 for r in sim.pulse_records(t0_s, t1_s)]


def board_summary(sim: GloveSimulator, path: str | None = None) -> dict[str, Any]:
    """What the board saw: heartbeats while armed, the longest gap, the gaps over 8 ms,
    watchdog trips, its clock; every gap (µs, a JSON list) is written to ``path`` when given:
    half an hour of heartbeats is more than one protocol line may carry."""
    with sim._lock:  # a consistent copy
        sim._advance(sim._now_us())  # a watchdog that expired since the last transfer
        gaps = list(sim.heartbeat_gaps_us) if path else None
        doc: dict[str, Any] = {
            "max_heartbeat_gap_us": sim.max_heartbeat_gap_us,
            "heartbeats": len(sim.heartbeat_gaps_us),
            "watchdog_trips": sim.watchdog_trips,
            "long_gaps": list(sim.long_gaps),
            "armed": sim.armed,
            "faults": int(sim.faults),
            "fault_time_s": sim.fault_time_s,
            "now_s": sim.now_s(),
        }
    if path:
        Path(path).write_text(json.dumps(gaps), encoding="utf-8")
        doc["heartbeat_gaps_path"] = path
    return doc


class RemoteBus:
    """An I2C bus whose board is a :mod:`sim_board` process (satisfies ``I2CBus``)."""

    def __init__(self, socket_path: str | Path) -> None:
        self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self._sock.connect(str(socket_path))
        self._reader = P.LineReader(self._sock)
        self._lock = threading.Lock()

    def call(self, method: str, *args: Any) -> Any:
        with self._lock:
            try:
                self._sock.sendall(P.encode({"m": method, "a": list(args)}))
                reply = self._reader.read()
            except OSError as exc:
                raise OSError(errno.EREMOTEIO, f"simulated board gone: {exc}") from exc
        if reply is None:
            raise OSError(errno.EREMOTEIO, "simulated board gone")
        if "e" in reply:
            code, message = reply["e"]
            raise OSError(code, message)
        return reply.get("r")

    def read_byte_data(self, i2c_addr: int, register: int, force: bool | None = None) -> int:
        return int(self.call("read_byte_data", i2c_addr, register))

    def write_byte_data(
        self, i2c_addr: int, register: int, value: int, force: bool | None = None
    ) -> None:
        self.call("write_byte_data", i2c_addr, register, value)

    def read_i2c_block_data(
        self, i2c_addr: int, register: int, length: int, force: bool | None = None
    ) -> list[int]:
        return list(self.call("read_i2c_block_data", i2c_addr, register, length))

    def write_i2c_block_data(
        self, i2c_addr: int, register: int, data: Sequence[int], force: bool | None = None
    ) -> None:
        self.call("write_i2c_block_data", i2c_addr, register, list(data))

    def write_byte(self, i2c_addr: int, value: int, force: bool | None = None) -> None:
        self.call("write_byte", i2c_addr, value)

    def close(self) -> None:
        with contextlib.suppress(OSError):
            self._sock.close()


class BoardServer:
    def __init__(self, sim: GloveSimulator, socket_path: str | Path) -> None:
        self.sim = sim
        self.socket_path = Path(socket_path)
        self._listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        with contextlib.suppress(FileNotFoundError):
            self.socket_path.unlink()
        old = os.umask(0o177)
        try:
            self._listener.bind(str(self.socket_path))
        finally:
            os.umask(old)
        self._listener.listen(8)

    def serve_forever(self) -> None:
        while True:
            conn, _ = self._listener.accept()
            threading.Thread(target=self._serve, args=(conn,), daemon=True).start()

    def _serve(self, conn: socket.socket) -> None:
        reader = P.LineReader(conn)
        with conn:
            while True:
                try:
                    message = reader.read()
                except ValueError:
                    return
                if message is None:
                    return
                conn.sendall(P.encode(self._handle(message)))

    def _handle(self, message: dict[str, Any]) -> dict[str, Any]:
        method, args = str(message.get("m")), list(message.get("a") or [])
        try:
            if method in BUS_METHODS:
                return {"r": getattr(self.sim, method)(*args)}
            if method == "trace":
                return {"r": trace_summary(self.sim, *args)}
            if method == "pulse_starts":
                return {"r": pulse_starts(self.sim, *args)}
            if method == "board":
                return {"r": board_summary(self.sim, *args)}
            if method == "inject":
                self.sim.inject(*args)
                return {"r": None}
        except OSError as exc:
            return {"e": [exc.errno or errno.EIO, str(exc)]}
        except (GloveError, ValueError, TypeError) as exc:
            return {"e": [errno.EINVAL, str(exc)]}
        return {"e": [errno.EINVAL, f"unknown method {method!r}"]}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m drivers.glove.sim_board", description=__doc__)
    p.add_argument("--socket", required=True)
    args = p.parse_args(argv)
    # The board is hardware: the machine's load must not delay its firmware. SCHED_FIFO above
    # the glove service's heartbeat where allowed (else as an ordinary process).
    from drivers.glove import realtime

    realtime.realtime_thread(realtime.FIFO_PRIORITY + 10, quiet=True)
    server = BoardServer(GloveSimulator(), args.socket)
    print("ready", flush=True)
    with contextlib.suppress(KeyboardInterrupt):
        server.serve_forever()
    return 0


if __name__ == "__main__":
    sys.exit(main())
