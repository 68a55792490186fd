"""A client of the glove service with the driver's API: the app's one way to the glove.

``connect_glove(...)`` returns a :class:`GloveClient`, which offers what the app uses of
:class:`~drivers.glove.driver.GloveDriver` (present_cell, present_cells, blank, wait,
set_intensity, stronger, weaker, set_level, update_settings, set_electrode_gains,
emergency_stop, rearm, listeners, settings, limit_ma, fault, close ...), so the in-process driver
and the service are interchangeable. When no service listens on the socket, the client starts
one (``python -m drivers.glove.service``) and waits for it; the service exits again when idle.
"""

from __future__ import annotations

import contextlib
import dataclasses
import fcntl
import hashlib
import itertools
import logging
import math
import os
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from drivers.bus import available_buses
from drivers.cells import Cell, ElectrodeMap, check_cell, electrode_map_for
from drivers.errors import DeviceNotFound, DriverError
from drivers.glove import protocol as P
from drivers.glove import registers as R
from drivers.glove.clock import RealClock
from drivers.glove.dispatch import EventDispatcher, Listener
from drivers.glove.errors import GloveError, GloveFault, GloveNotFound, StimulationStopped
from drivers.glove.events import EmergencyStop, FaultEvent, FaultKind, Rearmed
from drivers.glove.settings import SettingsError, StimulationSettings

log = logging.getLogger(__name__)

SOCKET_PATH_MAX = 100  # sun_path holds 108 bytes
START_TIMEOUT_S = 30.0
REQUEST_TIMEOUT_S = 30.0


class ServiceUnavailable(GloveError):
    """No glove service answers and none could be started."""


class UnknownUser(GloveError, ValueError):
    """The service has no profile for the user asked for."""


class GloveBusy(GloveError):
    """Another client holds the glove."""


_ERRORS: dict[str, type[Exception]] = {
    "StimulationStopped": StimulationStopped,
    "SettingsError": SettingsError,
    "GloveNotFound": GloveNotFound,
    "GloveFault": GloveFault,
    "ValueError": ValueError,
    "UnknownUser": UnknownUser,
    "GloveBusy": GloveBusy,
}


@dataclass(frozen=True)
class ServiceAddress:
    """Where the service listens and, to start one, what it is to open."""

    socket_path: Path
    db_path: Path | None = None  # the profile store (users' limits)
    calibration_dir: Path | None = None
    log_path: Path | None = None
    idle_exit_s: float | None = 10.0
    spawn: bool = True
    realtime: bool = True


def default_runtime_dir() -> Path:
    """$FINGEREYE_RUNTIME_DIR, else $XDG_RUNTIME_DIR/finger-eye, else /tmp/finger-eye-UID."""
    env = os.environ.get("FINGEREYE_RUNTIME_DIR")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_RUNTIME_DIR")
    if xdg:
        return Path(xdg) / "finger-eye"
    return Path(f"/tmp/finger-eye-{os.getuid()}")


def socket_path_for(runtime_dir: Path, bus_number: int | None) -> Path:
    """The glove's socket in ``runtime_dir`` (shortened under /tmp when too long for a socket)."""
    name = "glove-sim.sock" if bus_number is None else f"glove-i2c-{bus_number}.sock"
    path = runtime_dir / name
    if len(os.fsencode(path)) <= SOCKET_PATH_MAX:
        return path
    digest = hashlib.sha256(os.fsencode(path)).hexdigest()[:16]
    return Path(f"/tmp/finger-eye-{os.getuid()}") / f"{digest}-{name}"


class GloveClient:
    """The glove held through the service; the driver's API (see the module docstring)."""

    def __init__(self, sock: socket.socket, address: ServiceAddress) -> None:
        self.address = address
        self.clock = RealClock()
        self.background = True
        self._sock = sock
        self._reader = P.LineReader(sock)
        self._write_lock = threading.Lock()
        self._ids = itertools.count(1)
        self._pending: dict[int, tuple[threading.Event, list[dict[str, Any]]]] = {}
        self._pending_lock = threading.Lock()
        self._dispatch = EventDispatcher()
        self._stop_flag = threading.Event()
        self._lost = threading.Event()
        self._closed = False
        self._fault: FaultEvent | EmergencyStop | None = None
        self._state: dict[str, Any] = {}
        self.identity: R.Identity | None = None
        self.simulated = False
        self.user: str | None = None
        self.ceiling_ma: float | None = None
        self.realtime: dict[str, bool] = {}
        self.service_pid: int | None = None
        self._map: ElectrodeMap | None = None
        self._thread = threading.Thread(target=self._read_loop, name="glove-client", daemon=True)
        self._thread.start()
        self._dispatch.start()

    # ----------------------------------------------------------------- the connection
    def _read_loop(self) -> None:
        while True:
            try:
                message = self._reader.read()
            except ValueError:
                log.exception("glove service sent a malformed line")
                message = None
            if message is None:
                break
            if "event" in message:
                self._on_event(message["event"])
                continue
            with self._pending_lock:
                slot = self._pending.pop(message.get("id"), None)  # type: ignore[arg-type]
            if slot is not None:
                slot[1].append(message)
                slot[0].set()
        self._lost.set()
        self._stop_flag.set()
        if not self._closed:
            event = FaultEvent(self.clock.now(), FaultKind.INTERNAL, None, "glove service gone")
            if self._fault is None:
                self._fault = event
            self._dispatch.emit(event)
            log.error("the glove service closed the connection")
        with self._pending_lock:
            slots, self._pending = list(self._pending.values()), {}
        for done, _ in slots:
            done.set()

    def _on_event(self, doc: dict[str, Any]) -> None:
        try:
            event = P.event_from_json(doc)
        except (ValueError, TypeError, KeyError):
            log.warning("unknown glove event %r", doc.get("type"))
            return
        if isinstance(event, FaultEvent | EmergencyStop):
            if self._fault is None:
                self._fault = event
            self._stop_flag.set()
        elif isinstance(event, Rearmed):
            self._fault = None
            self._stop_flag.clear()
        self._dispatch.emit(event)  # type: ignore[arg-type]

    def request(self, op: str, **args: Any) -> Any:
        """Send one request and wait for its answer; errors raise their driver exception."""
        if self._lost.is_set():
            raise StimulationStopped("stimulation is stopped: the glove service is gone")
        request_id = next(self._ids)
        done: threading.Event = threading.Event()
        slot: list[dict[str, Any]] = []
        with self._pending_lock:
            self._pending[request_id] = (done, slot)
        data = P.encode({"id": request_id, "op": op, "args": args})
        try:
            with self._write_lock:
                self._sock.sendall(data)
        except OSError as exc:
            with self._pending_lock:
                self._pending.pop(request_id, None)
            raise StimulationStopped(f"stimulation is stopped: glove service: {exc}") from exc
        if not done.wait(REQUEST_TIMEOUT_S) or not slot:
            raise StimulationStopped("stimulation is stopped: the glove service did not answer")
        reply = slot[0]
        state = reply.get("state")
        if state is not None:
            self._state = state
            if state.get("fault") is not None and self._fault is None:
                self._fault = P.event_from_json(state["fault"])  # type: ignore[assignment]
                self._stop_flag.set()
        if not reply.get("ok"):
            error = reply.get("error") or {}
            cls = _ERRORS.get(str(error.get("type")), GloveError)
            raise cls(str(error.get("message", "glove service error")))
        return reply.get("result")

    def _hello(
        self,
        user: str | None,
        settings: StimulationSettings,
        intensity_ma: float | None,
        calibration: bool,
    ) -> None:
        result = self.request(
            "hello",
            version=P.VERSION,
            user=user,
            settings=P.settings_to_json(settings),
            intensity_ma=intensity_ma,
            calibration=calibration,
        )
        ident = result["identity"]
        self.identity = R.Identity(
            ident["who_am_i"],
            ident["fw_major"],
            ident["fw_minor"],
            ident["electrodes"],
            ident["serial"],
        )
        self._map = electrode_map_for(self.identity.electrodes)
        self.simulated = bool(result["simulated"])
        self.user = result["user"]
        self.ceiling_ma = float(result["ceiling_ma"])
        self.realtime = dict(result.get("realtime") or {})
        self.service_pid = result.get("pid")
        self._fault = None
        self._stop_flag.clear()

    def close(self) -> None:
        """Let go of the glove (the service blanks it at zero) and close the connection."""
        if self._closed:
            return
        try:
            if not self._lost.is_set():
                with contextlib.suppress(GloveError):
                    self.request("bye")
        finally:
            self._closed = True
            with contextlib.suppress(OSError):
                self._sock.shutdown(socket.SHUT_RDWR)
            self._sock.close()
            self._thread.join(2.0)
            self._dispatch.stop()

    def __enter__(self) -> GloveClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ----------------------------------------------------------------- listeners and state
    def add_listener(self, callback: Listener) -> None:
        self._dispatch.add(callback)

    def drain_events(self, timeout_s: float = 1.0) -> bool:
        """Deliver to the listeners every event the service sent before its last answer."""
        return self._dispatch.drain(timeout_s)

    def remove_listener(self, callback: Listener) -> None:
        self._dispatch.remove(callback)

    @property
    def electrode_map(self) -> ElectrodeMap:
        if self._map is None:
            raise StimulationStopped("the glove is not open")
        return self._map

    @property
    def fault(self) -> FaultEvent | EmergencyStop | None:
        return self._fault

    @property
    def settings(self) -> StimulationSettings:
        """The settings the service applied (after clamping to the user's limits)."""
        return P.settings_from_json(self._state["settings"])

    @property
    def limit_ma(self) -> float:
        return float(self._state["limit_ma"])

    @property
    def target_ma(self) -> float:
        return float(self._state["target_ma"])

    @property
    def level_ma(self) -> float:
        """The ramped intensity now (asks the service)."""
        self.request("status")
        return float(self._state["level_ma"])

    @property
    def electrode_gains(self) -> tuple[float, ...]:
        return tuple(self._state["electrode_gains"])

    def electrode_levels_ma(self) -> list[float]:
        self.request("status")
        return list(self._state["electrode_levels_ma"])

    # ----------------------------------------------------------------- stimulation
    def present_cell(self, cell: Cell, duration_s: float | None = None) -> None:
        check_cell(cell)
        if duration_s is not None and not duration_s > 0:
            raise ValueError("a cell's duration must be positive")
        self.request("present_cell", cell=cell, duration_s=duration_s)

    def blank(self) -> None:
        self.request("blank")

    def present_cells(
        self, cells: Sequence[Cell], cell_s: float, gap_s: float = 0.0
    ) -> list[tuple[float, Cell]]:
        """Present cells one after another, blocking; stops early on a fault or a stop."""
        shown: list[tuple[float, Cell]] = []
        for cell in cells:
            if self._fault is not None:
                break
            self.present_cell(cell, cell_s)
            shown.append((self.clock.now(), cell))
            if self.wait(cell_s):
                break
            if gap_s > 0:
                self.blank()
                if self.wait(gap_s):
                    break
        if self._fault is None:
            self.blank()
        return shown

    def wait(self, seconds: float) -> bool:
        """Let time pass; True if stimulation was stopped meanwhile."""
        end = self.clock.now() + seconds
        while True:
            left = end - self.clock.now()
            if left <= 0 or self._stop_flag.is_set():
                break
            self._stop_flag.wait(min(left, 0.1))
        return self._fault is not None

    def set_intensity(self, intensity_ma: float, reason: str = "request") -> float:
        if not math.isfinite(intensity_ma):
            raise ValueError("intensity must be a number of mA")
        return float(self.request("set_intensity", ma=float(intensity_ma), reason=reason))

    def stronger(self, step_ma: float = 0.5) -> float:
        return self.set_intensity(self.target_ma + step_ma, "stronger")

    def weaker(self, step_ma: float = 0.5) -> float:
        return self.set_intensity(self.target_ma - step_ma, "weaker")

    def set_level(self, level: int, levels: int = 10) -> float:
        if not 0 <= level <= levels:
            raise ValueError(f"intensity level {level} is outside 0-{levels}")
        return float(self.request("set_level", level=level, levels=levels))

    def update_settings(self, settings: StimulationSettings, calibration: bool = False) -> None:
        """New settings; the service clamps them to the user's limits (see ``settings``)."""
        self.request(
            "update_settings", settings=P.settings_to_json(settings), calibration=calibration
        )

    def set_electrode_gains(self, gains: Sequence[float]) -> None:
        self.update_settings(dataclasses.replace(self.settings, electrode_gains=tuple(gains)))

    def set_user(self, user: str | None) -> None:
        """Another reader: their limits from now on (``UnknownUser`` if no such profile)."""
        result = self.request("set_user", user=user)
        self.user = result["user"]
        self.ceiling_ma = float(result["ceiling_ma"])

    def emergency_stop(self, source: str = "api") -> None:
        """Zero the output now (any thread). The flag is set first, so ``wait`` returns."""
        self._stop_flag.set()
        if self._fault is None:
            self._fault = EmergencyStop(self.clock.now(), source)
        self.request("emergency_stop", source=source)

    def rearm(self) -> None:
        self.request("rearm")
        self._fault = None
        self._stop_flag.clear()

    def measure_impedances(self) -> list[float | None]:
        return list(self.request("measure_impedances"))

    # ----------------------------------------------------------------- the simulator
    def inject(
        self, kind: str, at_s: float, electrode: int | None = None, duration_s: float | None = None
    ) -> None:
        """Make the simulated board fail at ``at_s`` (monotonic clock; simulator only)."""
        self.request("inject", kind=kind, at_s=at_s, electrode=electrode, duration_s=duration_s)

    def keep_record(self, from_s: float) -> None:
        """Have the simulated board keep what flows from ``from_s`` (monotonic clock) on while
        this client holds the glove, for a trace of all of it later (else it keeps a minute)."""
        self.request("keep_record", from_s=from_s)

    def trace(
        self,
        t0_s: float,
        t1_s: float,
        rate_hz: int,
        path: str | Path | None = None,
        origin_s: float | None = None,
    ) -> dict[str, Any]:
        """The simulated board's own record of ``[t0_s, t1_s]``: peaks (and a CSV at ``path``,
        written by the service)."""
        doc: dict[str, Any] = self.request(
            "trace",
            t0_s=t0_s,
            t1_s=t1_s,
            rate_hz=rate_hz,
            path=None if path is None else str(Path(path).resolve()),
            origin_s=t0_s if origin_s is None else origin_s,
        )
        return doc

    def board(self) -> dict[str, Any]:
        """The simulated board's heartbeat gaps (while armed) and watchdog trips."""
        doc: dict[str, Any] = self.request("board")
        return doc


# --------------------------------------------------------------------------- connecting
def connect_glove(
    address: ServiceAddress,
    bus_number: int | None = None,
    *,
    user: str | None = None,
    settings: StimulationSettings | None = None,
    intensity_ma: float | None = None,
    calibration: bool = False,
) -> GloveClient:
    """Hold the glove through its service (started when none runs).

    Args:
        address: the service's socket and, to start one, the profile store and calibrations.
        bus_number: the glove on I2C bus N; None: the board simulator.
        user: whose limits apply (a profile name); None: the device's default ceiling.
        settings: what the caller asks for; the service clamps it to the user's limits.
        intensity_ma: the intensity to start at (ramped, clamped).
        calibration: up to the clinician's ceiling, not only to the comfort maximum.
    """
    sock = _connect(address, bus_number)
    client = GloveClient(sock, address)
    try:
        client._hello(user, settings or StimulationSettings(), intensity_ma, calibration)
    except BaseException:
        client._closed = True
        client.close()
        raise
    return client


def start_service(address: ServiceAddress, bus_number: int | None = None) -> threading.Thread:
    """Start the service in the background when none listens, and return at once.

    A front end calls this first thing, so the service (a process of its own) starts on the
    other core while the front end loads; ``connect_glove`` later waits for this one (the
    starter's lock) rather than starting a second. What goes wrong here is only logged: the
    same connect, made for real, raises it.
    """

    def start() -> None:
        try:
            _connect(address, bus_number).close()
        except (DriverError, OSError) as exc:
            log.info("the glove service was not started early: %s", exc)

    thread = threading.Thread(target=start, name="glove-service-start", daemon=True)
    thread.start()
    return thread


def observe_glove(address: ServiceAddress) -> GloveClient:
    """A connection that does not take the glove: status, the simulated board's trace and
    heartbeat gaps, the emergency stop (any client may stop the glove)."""
    sock = _try_connect(address.socket_path)
    if sock is None:
        raise ServiceUnavailable(f"no glove service on {address.socket_path}")
    return GloveClient(sock, address)


def _try_connect(path: Path) -> socket.socket | None:
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        sock.connect(str(path))
    except OSError:
        sock.close()
        return None
    return sock


def _connect(address: ServiceAddress, bus_number: int | None) -> socket.socket:
    path = address.socket_path
    sock = _try_connect(path)
    if sock is not None:
        return sock
    if not address.spawn:
        raise ServiceUnavailable(f"no glove service on {path}")
    if bus_number is not None and bus_number not in available_buses():
        raise DeviceNotFound(f"no I2C bus {bus_number} (/dev/i2c-{bus_number} does not exist)")
    path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
    # One starter at a time: a second client waits for the first one's service.
    with open(str(path) + ".lock", "a+") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        sock = _try_connect(path)
        if sock is not None:
            return sock
        proc = _spawn(address, bus_number)
        deadline = time.monotonic() + START_TIMEOUT_S
        while time.monotonic() < deadline:
            sock = _try_connect(path)
            if sock is not None:
                return sock
            if proc.poll() is not None:
                break
            time.sleep(0.02)
    raise ServiceUnavailable(f"the glove service did not start{_why(address.log_path)}")


def _why(log_path: Path | None) -> str:
    """The service's own last word on why it could not start, from its log."""
    if log_path is None:
        return ""
    try:
        lines = log_path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError:
        return ""
    for line in reversed(lines[-20:]):
        if "cannot start:" in line:
            return ": " + line.split("cannot start:", 1)[1].strip()
    return f" (see {log_path})"


def _spawn(address: ServiceAddress, bus_number: int | None) -> subprocess.Popen[bytes]:
    cmd = [sys.executable, "-m", "drivers.glove.service", "--socket", str(address.socket_path)]
    cmd += ["--sim"] if bus_number is None else ["--bus", str(bus_number)]
    if address.db_path is not None:
        cmd += ["--db", str(address.db_path)]
    if address.calibration_dir is not None:
        cmd += ["--calibration-dir", str(address.calibration_dir)]
    if address.idle_exit_s is not None:
        cmd += ["--idle-exit-s", str(address.idle_exit_s)]
    if address.log_path is not None:
        address.log_path.parent.mkdir(parents=True, exist_ok=True)
        cmd += ["--log", str(address.log_path)]
    if not address.realtime:
        cmd += ["--no-realtime"]
    log.info("starting the glove service: %s", " ".join(cmd))
    root = Path(__file__).resolve().parents[2]  # the service imports drivers and profiles
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(root), env.get("PYTHONPATH")) if p)
    return subprocess.Popen(
        cmd,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL if address.log_path else None,
        start_new_session=True,  # not killed with the terminal's process group
        env=env,
        close_fds=True,
    )
