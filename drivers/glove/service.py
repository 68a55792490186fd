"""The glove service: one process alone drives the glove; front ends are its clients.

The pattern of BRLTTY's daemon with BrlAPI clients. The service opens the I2C bus (or the board
simulator), runs the driver's heartbeat on a real-time thread where the system allows it, and
owns the ramps, faults, gains, the emergency stop and every user's limits: each request is
clamped to the connected user's clinician ceiling and comfort maximum from the profile store
(``user_limits``), and the prolonged-use limits are watched here (``usage``). One client holds
the glove at a time; any client may stop it. A client that goes away (closed socket, crash,
SIGKILL) leaves the glove blank at zero intensity at once; if the service dies, the board's
watchdog disarms it within 100 ms.

Run: ``python -m drivers.glove.service --socket PATH (--sim | --bus N) [--db PROFILES.sqlite3]``
(the client starts it on demand; packaging/systemd/finger-eye-glove.service runs it for good).
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import gc
import json
import logging
import os
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from drivers.bus import I2CBus, open_bus
from drivers.glove import protocol as P
from drivers.glove import realtime
from drivers.glove.board_lock import BoardLock
from drivers.glove.driver import GloveDriver
from drivers.glove.errors import GloveError, GloveNotFound, StimulationStopped
from drivers.glove.events import UsageLimitReached, UsageWarning
from drivers.glove.hv_identification import HvCalibration
from drivers.glove.physics import MIN_RATE_HZ
from drivers.glove.settings import SettingsError, StimulationSettings
from drivers.glove.sim_board import RemoteBus, board_summary, pulse_starts, trace_summary
from drivers.glove.simulator import GloveSimulator
from drivers.glove.usage import UsageWatch
from drivers.glove.user_limits import LimitStore, UnknownUser, UserLimits, clamp_settings

log = logging.getLogger(__name__)

DEFAULT_IDLE_EXIT_S = 10.0
# The in-service board simulator keeps the last minute of what flowed, and all of it from when
# a client asked (``keep_record``): reading for hours must not grow the service's memory.
SIM_RECORD_S = 60.0
# The watchdog written every 5 ms (20 per board watchdog window); the full service every 20 ms.
SERVICE_HEARTBEAT_S = 0.005


class GloveBusy(GloveError):
    """Another client holds the glove."""


class BadRequest(GloveError):
    """A request the protocol does not know or with wrong arguments."""


class _Client:
    def __init__(self, sock: socket.socket, number: int) -> None:
        self.sock = sock
        self.number = number
        self.write_lock = threading.Lock()
        self.user: str | None = None
        self.calibration = False
        self.requested = StimulationSettings()
        self.record_hold: int | None = None  # the simulator keeps its record from then on

    def send(self, message: dict[str, Any]) -> None:
        data = P.encode(message)
        # a client gone: its reader thread sees the close and releases the glove
        with self.write_lock, contextlib.suppress(OSError):
            self.sock.sendall(data)


class GloveService:
    """Serve one glove's driver to clients over a Unix socket."""

    def __init__(
        self,
        bus: I2CBus,
        socket_path: str | Path,
        limits: LimitStore,
        *,
        simulator: GloveSimulator | None = None,
        calibration: HvCalibration | None = None,
        idle_exit_s: float | None = None,
        use_realtime: bool = True,
        realtime_info: dict[str, bool] | None = None,
    ) -> None:
        self.bus = bus
        self.calibration = calibration
        self.use_realtime = use_realtime
        self._driver: GloveDriver | None = None
        self.socket_path = Path(socket_path)
        self.limits = limits
        self.simulator = simulator
        self.idle_exit_s = idle_exit_s
        self.realtime = realtime_info or {}
        self._owner: _Client | None = None
        self._owner_lock = threading.RLock()
        self._user_limits: UserLimits | None = None
        self._usage: UsageWatch | None = None
        self._stop = threading.Event()
        self._clients = 0
        self._idle_since = time.monotonic()
        self._listener: socket.socket | None = None
        self.board_lock: BoardLock | None = None  # a real board's, held until shutdown
        self.socket_mode = 0o600  # or 0o660 with a group for the device's users (systemd unit)
        self.released_at_s: list[float] = []
        self.slow_beats: collections.deque[tuple[float, float, str]] = collections.deque(
            maxlen=1000
        )  # when each client let go or was seen gone
        # the heartbeat's late wakes and slow beats (FINGEREYE_GLOVE_DIAG=1), every client's
        self.late_wakes: collections.deque[dict[str, object]] = collections.deque(maxlen=20_000)

    # ----------------------------------------------------------------- the driver
    @property
    def driver(self) -> GloveDriver:
        """The open glove (a client holds it); ``StimulationStopped`` when none does."""
        driver = self._driver
        if driver is None:
            raise StimulationStopped("the glove is not open")
        return driver

    def _open_driver(self, settings: StimulationSettings) -> GloveDriver:
        """Open the glove for one client: identity, HV line (identified once), impedance probe
        with the user's gains (a gain-0 electrode is never probed), armed from zero."""
        setup_ok: list[bool] = []

        def loop_setup() -> None:
            setup_ok.append(realtime.realtime_thread() if self.use_realtime else False)

        driver = GloveDriver(
            self.bus,
            settings,
            calibration=self.calibration,
            loop_setup=loop_setup,
            heartbeat_s=SERVICE_HEARTBEAT_S,
        )
        driver.add_listener(self._forward)
        # From arming to the heartbeat thread's first beat this thread is the board's only
        # heartbeat: on a loaded machine it must not wait behind other processes.
        if self.use_realtime:
            realtime.realtime_thread(quiet=True)
        try:
            driver.open()  # GloveError/SettingsError: nothing was armed
        finally:
            if self.use_realtime:
                realtime.realtime_thread(realtime.CLIENT_PRIORITY, quiet=True)
                # the event thread open() started inherited the heartbeat's priority: it
                # sends events to clients and must never be level with the heartbeat
                events = driver._dispatch._thread
                if events is not None and events.native_id is not None:
                    realtime.realtime_thread(
                        realtime.CLIENT_PRIORITY, quiet=True, tid=events.native_id
                    )
        self.calibration = driver.calibration
        deadline = time.monotonic() + 1.0
        while not setup_ok and time.monotonic() < deadline:
            time.sleep(0.002)
        self.realtime["heartbeat_fifo"] = bool(setup_ok and setup_ok[0])
        self._driver = driver
        return driver

    def _close_driver(self) -> None:
        driver, self._driver = self._driver, None
        if driver is not None:
            driver.close()  # outputs at zero, heartbeat stopped: the board disarmed
            self.slow_beats.extend(driver.slow_beats)
            self.late_wakes.extend(driver.late_wakes)

    # ----------------------------------------------------------------- life cycle
    def listen(self) -> None:
        """Bind the socket (0600); a live service already there is ``GloveBusy``."""
        self.socket_path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
        if self.socket_path.exists():
            probe = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            try:
                probe.connect(str(self.socket_path))
            except OSError:
                self.socket_path.unlink()  # stale: its service is gone
            else:
                probe.close()
                raise GloveBusy(f"a glove service already listens on {self.socket_path}")
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        old = os.umask(0o177)
        try:
            sock.bind(str(self.socket_path))
        finally:
            os.umask(old)
        os.chmod(self.socket_path, self.socket_mode)
        sock.listen(8)
        sock.settimeout(0.5)
        self._listener = sock

    def serve_forever(self) -> None:
        """Accept clients until stopped (a signal, or idle for ``idle_exit_s``)."""
        if self._listener is None:
            self.listen()
        assert self._listener is not None
        realtime.sd_notify("READY=1")
        period = realtime.watchdog_period_s()
        if period:
            threading.Thread(target=self._systemd_watchdog, args=(period,), daemon=True).start()
        try:
            while not self._stop.is_set():
                try:
                    conn, _ = self._listener.accept()
                except TimeoutError:
                    self._check_idle()
                    continue
                except OSError:
                    if self._stop.is_set():
                        break
                    raise
                self._clients += 1
                client = _Client(conn, self._clients)
                threading.Thread(
                    target=self._serve_client,
                    args=(client,),
                    name=f"glove-client-{client.number}",
                    daemon=True,
                ).start()
        finally:
            self.shutdown()

    def stop(self) -> None:
        self._stop.set()

    def shutdown(self) -> None:
        """Outputs to zero, the driver closed, the socket removed."""
        self._stop.set()
        if self._usage is not None:
            self._usage.halt()
        with contextlib.suppress(Exception):
            self._close_driver()
        with contextlib.suppress(Exception):
            self.bus.close()
        if self.board_lock is not None:
            self.board_lock.release()
            self.board_lock = None
        if self._listener is not None:
            self._listener.close()
            self._listener = None
            with contextlib.suppress(FileNotFoundError):
                self.socket_path.unlink()
        realtime.sd_notify("STOPPING=1")

    def _check_idle(self) -> None:
        with self._owner_lock:
            busy = self._owner is not None
        if busy:
            self._idle_since = time.monotonic()
        elif (
            self.idle_exit_s is not None and time.monotonic() - self._idle_since > self.idle_exit_s
        ):
            log.info("glove service idle for %.0f s: exiting", self.idle_exit_s)
            self._stop.set()
        if not self.socket_path.exists():
            log.warning("glove service socket %s removed: exiting", self.socket_path)
            self._stop.set()

    def _systemd_watchdog(self, period_s: float) -> None:
        while not self._stop.wait(period_s):
            driver = self._driver
            thread = None if driver is None else driver._thread
            if driver is not None and (thread is None or not thread.is_alive()):
                log.error("glove heartbeat thread died: no systemd watchdog ping")
                return  # systemd restarts the service; the board's watchdog has zeroed it
            realtime.sd_notify("WATCHDOG=1")

    # ----------------------------------------------------------------- one client
    def _serve_client(self, client: _Client) -> None:
        # A request holds the driver's lock for a moment; preempted there by an ordinary
        # process it would hold up the heartbeat thread (priority inversion): so requests run
        # on SCHED_FIFO too, below the heartbeat.
        if self.use_realtime:
            realtime.realtime_thread(realtime.CLIENT_PRIORITY, quiet=True)
        reader = P.LineReader(client.sock)
        try:
            while not self._stop.is_set():
                try:
                    message = reader.read()
                except ValueError as exc:
                    client.send({"id": None, "ok": False, "error": _error("BadRequest", exc)})
                    break
                if message is None:
                    break
                reply = self._handle(client, message)
                client.send(reply)
                if reply.get("close"):
                    break
        finally:
            self._release(client, "client gone")
            with contextlib.suppress(OSError):
                client.sock.close()

    def _release(self, client: _Client, why: str) -> None:
        """The client let go (or vanished): blank, intensity to zero, usage watch stopped."""
        with self._owner_lock:
            if self._owner is not client:
                return
            self._owner = None
            self._idle_since = time.monotonic()
            self.released_at_s.append(self._idle_since)
            usage, self._usage = self._usage, None
            hold, client.record_hold = client.record_hold, None
        if hold is not None and self.simulator is not None:
            self.simulator.release_record(hold)
        if usage is not None:
            usage.halt()
        driver = self._driver
        if driver is not None:
            # Blank at once (the board finishes the pulse in progress and stops: zero within
            # one pulse period, no step up), then close: disarmed, heartbeat stopped.
            with contextlib.suppress(GloveError):
                driver.blank()
            with contextlib.suppress(GloveError, ValueError):
                driver.set_intensity(0.0, "released")
            with contextlib.suppress(GloveError):
                self._close_driver()
        log.info("glove released by client %d (%s)", client.number, why)

    def _handle(self, client: _Client, message: dict[str, Any]) -> dict[str, Any]:
        request_id = message.get("id")
        op = str(message.get("op"))
        args = message.get("args") or {}
        try:
            if op != "hello" and op not in _ANY_CLIENT and self._owner is not client:
                raise GloveBusy("this client does not hold the glove (send hello first)")
            handler = _OPS.get(op)
            if handler is None:
                raise BadRequest(f"unknown request {op!r}")
            result = handler(self, client, args)
            # the events this request caused reach the client before its answer
            self._drain()
        except P.VersionError as exc:
            return {
                "id": request_id,
                "ok": False,
                "error": _error("VersionMismatch", exc),
                "close": True,
            }
        except (GloveError, ValueError, TypeError, KeyError) as exc:
            self._drain()
            return {"id": request_id, "ok": False, "error": _error(_error_type(exc), exc)}
        return {"id": request_id, "ok": True, "result": result, "state": self._state()}

    def _drain(self) -> None:
        driver = self._driver
        if driver is not None:
            driver._dispatch.drain()

    def _forward(self, event: object) -> None:
        owner = self._owner
        if owner is not None:
            owner.send({"event": P.event_to_json(event)})

    def _state(self) -> dict[str, Any] | None:
        d = self._driver
        if d is None:
            return None
        fault = d.fault
        return {
            "limit_ma": d.limit_ma,
            "target_ma": d.target_ma,
            "level_ma": d.level_ma,
            "fault": None if fault is None else P.event_to_json(fault),
            "settings": P.settings_to_json(d.settings),
            "electrode_gains": list(d.electrode_gains),
            "electrode_levels_ma": d.electrode_levels_ma(),
        }

    # ----------------------------------------------------------------- requests
    def _hello(self, client: _Client, args: dict[str, Any]) -> dict[str, Any]:
        version = args.get("version")
        if version != P.VERSION:
            raise P.VersionError(f"glove service speaks protocol {P.VERSION}, not {version!r}")
        user = args.get("user")
        limits = self.limits.for_user(None if user is None else str(user))  # UnknownUser
        requested = P.settings_from_json(args.get("settings") or {})
        calibration = bool(args.get("calibration", False))
        with self._owner_lock:
            if self._owner is not None and self._owner is not client:
                raise GloveBusy("the glove is in use by another client")
            if limits.daily_total_s is not None and limits.used_today_s >= limits.daily_total_s:
                raise StimulationStopped("today's reading time limit is reached")
            self._owner = client
        client.user, client.calibration, client.requested = limits.user, calibration, requested
        self._user_limits = limits
        try:
            self._close_driver()  # the same client again: a fresh start
            d = self._open_driver(clamp_settings(requested, limits, calibration))
        except BaseException:
            with self._owner_lock:
                self._owner = None
            raise
        intensity = args.get("intensity_ma")
        if intensity is not None:
            d.set_intensity(float(intensity))
        self._start_usage(client, limits)
        ident = d.identity
        assert ident is not None
        return {
            "version": P.VERSION,
            "user": limits.user,
            "ceiling_ma": limits.clinician_ceiling_ma,
            "comfort_max_ma": limits.comfort_max_ma,
            "identity": {
                "who_am_i": ident.who_am_i,
                "fw_major": ident.fw_major,
                "fw_minor": ident.fw_minor,
                "electrodes": ident.electrodes,
                "serial": ident.serial,
            },
            "simulated": self.simulator is not None or isinstance(self.bus, RemoteBus),
            "realtime": self.realtime,
            "pid": os.getpid(),
        }

    def _start_usage(self, client: _Client, limits: UserLimits) -> None:
        if self._usage is not None:
            self._usage.halt()
            self._usage = None
        if limits.user is None or (limits.max_session_s is None and limits.daily_total_s is None):
            return
        user = limits.user

        def warn(limit: str, left_s: float) -> None:
            log.info("usage: %s, %s limit in %.0f s", user, limit, left_s)
            client.send(
                {"event": P.event_to_json(UsageWarning(time.monotonic(), user, limit, left_s))}
            )

        def reached(limit: str) -> None:
            log.warning(
                "usage: %s reached the %s limit; stimulation ramped down and stopped", user, limit
            )
            client.send(
                {"event": P.event_to_json(UsageLimitReached(time.monotonic(), user, limit))}
            )
            self._ramp_down_and_stop(f"{limit} time limit")

        self._usage = UsageWatch(limits, warn, reached)
        self._usage.start()

    def _ramp_down_and_stop(self, why: str) -> None:
        d = self.driver
        with contextlib.suppress(GloveError, ValueError):
            d.set_intensity(0.0, "limit")
            deadline = time.monotonic() + 3.0  # 4 mA/s: 10 mA in 2.5 s
            while d.level_ma > 1e-6 and time.monotonic() < deadline and d.fault is None:
                time.sleep(0.02)
        d.emergency_stop(why)

    def _require_not_limited(self) -> None:
        usage = self._usage
        if usage is not None and usage.reached is not None:
            raise StimulationStopped(f"the {usage.reached} reading time limit is reached")

    def _present_cell(self, _c: _Client, args: dict[str, Any]) -> None:
        self._require_not_limited()
        duration = args.get("duration_s")
        self.driver.present_cell(int(args["cell"]), None if duration is None else float(duration))

    def _blank(self, _c: _Client, _a: dict[str, Any]) -> None:
        self.driver.blank()

    def _set_intensity(self, _c: _Client, args: dict[str, Any]) -> float:
        return self.driver.set_intensity(float(args["ma"]), str(args.get("reason", "request")))

    def _set_level(self, _c: _Client, args: dict[str, Any]) -> float:
        return self.driver.set_level(int(args["level"]), int(args.get("levels", 10)))

    def _update_settings(self, client: _Client, args: dict[str, Any]) -> dict[str, Any]:
        requested = P.settings_from_json(args["settings"])
        calibration = bool(args.get("calibration", False))
        limits = self._user_limits
        assert limits is not None
        client.requested, client.calibration = requested, calibration
        self.driver.update_settings(clamp_settings(requested, limits, calibration))
        return P.settings_to_json(self.driver.settings)

    def _set_user(self, client: _Client, args: dict[str, Any]) -> dict[str, Any]:
        user = args.get("user")
        limits = self.limits.for_user(None if user is None else str(user))
        self._user_limits = limits
        client.user = limits.user
        self.driver.update_settings(clamp_settings(client.requested, limits, client.calibration))
        self._start_usage(client, limits)
        return {"user": limits.user, "ceiling_ma": limits.clinician_ceiling_ma}

    def _emergency_stop(self, _c: _Client, args: dict[str, Any]) -> None:
        driver = self._driver
        if driver is not None:  # else nothing is armed
            driver.emergency_stop(str(args.get("source", "client")))

    def _rearm(self, _c: _Client, _a: dict[str, Any]) -> None:
        self._require_not_limited()
        self.driver.rearm()

    def _measure(self, _c: _Client, _a: dict[str, Any]) -> list[float | None]:
        return self.driver.measure_impedances()

    def _keep_record(self, client: _Client, args: dict[str, Any]) -> None:
        """Keep what flows from ``from_s`` on until this client lets the glove go (the
        in-service simulator only: the sim_board process keeps all of it)."""
        if self.simulator is None or client.record_hold is not None:
            return
        client.record_hold = self.simulator.hold_record(float(args["from_s"]))

    def _inject(self, _c: _Client, args: dict[str, Any]) -> None:
        duration = args.get("duration_s")
        call = (
            str(args["kind"]),
            float(args["at_s"]),
            args.get("electrode"),
            None if duration is None else float(duration),
        )
        if isinstance(self.bus, RemoteBus):
            self.bus.call("inject", *call)
        else:
            self._sim().inject(*call)

    def _trace(self, _c: _Client, args: dict[str, Any]) -> dict[str, Any]:
        """The simulator's own record of a window: peaks, and the CSV when ``path`` is given."""
        realtime.ordinary_thread()  # rendering is long: never ahead of anything else
        try:
            return self._render_trace(args)
        finally:
            if self.use_realtime:
                realtime.realtime_thread(realtime.CLIENT_PRIORITY, quiet=True)

    def _render_trace(self, args: dict[str, Any]) -> dict[str, Any]:
        call = (
            float(args["t0_s"]),
            float(args["t1_s"]),
            int(args.get("rate_hz", MIN_RATE_HZ)),
            None if not args.get("path") else str(args["path"]),
            float(args.get("origin_s", args["t0_s"])),
        )
        if isinstance(self.bus, RemoteBus):
            doc: dict[str, Any] = self.bus.call("trace", *call)
            return doc
        return trace_summary(self._sim(), *call)

    def _pulses(self, _c: _Client, args: dict[str, Any]) -> list[float]:
        """When each pulse of a window began, on the simulated board's own schedule."""
        call = (float(args["t0_s"]), float(args["t1_s"]))
        if isinstance(self.bus, RemoteBus):
            starts: list[float] = self.bus.call("pulse_starts", *call)
            return starts
        return pulse_starts(self._sim(), *call)

    def _board(self, _c: _Client, args: dict[str, Any]) -> dict[str, Any]:
        """What the simulated board saw: heartbeats (while armed), the longest gap, watchdog
        trips; every gap written to ``path`` when asked."""
        path = None if not args.get("path") else str(args["path"])
        if isinstance(self.bus, RemoteBus):
            doc: dict[str, Any] = self.bus.call("board", path)
            return doc
        return board_summary(self._sim(), path)

    def _status(self, _c: _Client, args: dict[str, Any]) -> dict[str, Any]:
        driver = self._driver
        running = [] if driver is None else driver.late_wakes
        if args.get("late_wakes_path"):  # FINGEREYE_GLOVE_DIAG=1: too many for one reply
            late_wakes = [*self.late_wakes, *running]
            Path(str(args["late_wakes_path"])).write_text(json.dumps(late_wakes))
        return {
            "slow_beats": [*self.slow_beats, *([] if driver is None else driver.slow_beats)][-50:],
            "slow_gc": list(SLOW_GC)[-50:],
            "late_wakes": len(self.late_wakes) + len(running),
            "pid": os.getpid(),
            # the threads that run Python (the kernel's ids): the ones that can hold the GIL
            "threads": {t.name: t.native_id for t in threading.enumerate()},
            "busy": self._owner is not None,
            "released_at_s": self.released_at_s[-10:],
            "realtime": self.realtime,
            "simulated": self.simulator is not None,
        }

    def _bye(self, client: _Client, _a: dict[str, Any]) -> None:
        self._release(client, "closed")

    def _sim(self) -> GloveSimulator:
        if self.simulator is None:
            raise BadRequest("only the board simulator has a trace and injected faults")
        return self.simulator


_OPS: dict[str, Callable[[GloveService, _Client, dict[str, Any]], Any]] = {
    "hello": GloveService._hello,
    "present_cell": GloveService._present_cell,
    "blank": GloveService._blank,
    "set_intensity": GloveService._set_intensity,
    "set_level": GloveService._set_level,
    "update_settings": GloveService._update_settings,
    "set_user": GloveService._set_user,
    "emergency_stop": GloveService._emergency_stop,
    "rearm": GloveService._rearm,
    "measure_impedances": GloveService._measure,
    "inject": GloveService._inject,
    "keep_record": GloveService._keep_record,
    "trace": GloveService._trace,
    "board": GloveService._board,
    "pulses": GloveService._pulses,
    "status": GloveService._status,
    "bye": GloveService._bye,
}
# Anyone may stop the glove or ask how it is; the rest needs the glove (hello).
_ANY_CLIENT = frozenset({"emergency_stop", "status", "board", "trace", "pulses"})


def _error_type(exc: BaseException) -> str:
    for cls in type(exc).__mro__:
        if cls.__name__ in P.ERROR_TYPES:
            return cls.__name__
    return "GloveError" if isinstance(exc, GloveError) else "BadRequest"


def _error(kind: str, exc: BaseException) -> dict[str, str]:
    return {"type": kind, "message": str(exc)}


# --------------------------------------------------------------------------- the process
def open_service(
    socket_path: str | Path,
    *,
    bus_number: int | None,
    db_path: str | Path | None,
    calibration_dir: str | Path | None = None,
    idle_exit_s: float | None = None,
    use_realtime: bool = True,
    simulator: GloveSimulator | None = None,
    sim_board: str | Path | None = None,
) -> GloveService:
    """Open the bus (N, else the simulator, in here or the ``sim_board`` process) and check the
    glove answers; the driver is opened for each client that takes the glove."""
    info = {"memory_locked": realtime.lock_memory() if use_realtime else False}
    if simulator is None and bus_number is None and not sim_board:
        simulator = GloveSimulator(record_s=SIM_RECORD_S)
    sim = simulator if bus_number is None and not sim_board else None
    bus: I2CBus
    board_lock: BoardLock | None = None
    if sim_board:
        bus = RemoteBus(sim_board)
    elif sim is not None:
        bus = sim
    else:
        # a real board: not while `glove selftest`/`calibrate-hv` holds it (BoardInUse)
        board_lock = BoardLock(Path(socket_path), "the glove service")
        try:
            bus = open_bus(bus_number)  # type: ignore[arg-type]
        except BaseException:
            board_lock.release()
            raise
    try:
        calibration = _stored_calibration(bus, calibration_dir)
    except BaseException:
        bus.close()
        if board_lock is not None:
            board_lock.release()
        raise
    service = GloveService(
        bus,
        socket_path,
        LimitStore(db_path),
        simulator=sim,
        calibration=calibration,
        idle_exit_s=idle_exit_s,
        use_realtime=use_realtime,
        realtime_info=info,
    )
    service.board_lock = board_lock
    return service


def _stored_calibration(bus: I2CBus, directory: str | Path | None) -> HvCalibration | None:
    if directory is None:
        return None
    from drivers.glove import registers as R
    from drivers.glove.link import BoardLink

    ident = R.parse_identity(BoardLink(bus, R.DEFAULT_ADDRESS).read(R.IDENTITY))
    if ident.who_am_i != R.WHO_AM_I_VALUE:
        raise GloveNotFound(f"no Finger-Eye glove at 0x{R.DEFAULT_ADDRESS:02X}")
    path = Path(directory) / f"FE-{ident.serial:08X}.hv.json"
    if not path.exists():
        return None
    try:
        cal = HvCalibration.load(path)
    except GloveError:
        return None
    return cal if cal.serial == ident.serial else None


SLOW_GC: collections.deque[tuple[float, float, int]] = collections.deque(maxlen=200)


def _watch_gc() -> None:
    """Record garbage collections over 2 ms (start, seconds, generation): they hold the GIL."""
    started: list[float] = []

    def callback(phase: str, info: dict[str, int]) -> None:
        if phase == "start":
            started[:] = [time.monotonic()]
        elif started:
            took = time.monotonic() - started[0]
            if took > 0.002:
                SLOW_GC.append((started[0], took, info.get("generation", -1)))

    gc.callbacks.append(callback)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m drivers.glove.service", description=__doc__)
    p.add_argument("--socket", required=True, help="the Unix socket to listen on")
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--sim", action="store_true", help="the board simulator")
    where.add_argument("--bus", type=int, metavar="N", help="I2C bus N")
    where.add_argument(
        "--sim-board", metavar="PATH", help="the board simulator in its own process (sim_board)"
    )
    p.add_argument("--db", help="the profile database (users' limits)")
    p.add_argument("--calibration-dir", help="stored HV calibrations (FE-XXXXXXXX.hv.json)")
    p.add_argument("--idle-exit-s", type=float, help="exit after this long without a client")
    p.add_argument("--no-realtime", action="store_true", help="no SCHED_FIFO, no mlockall")
    p.add_argument("--log", help="log file (default: stderr)")
    p.add_argument(
        "--socket-mode", type=lambda v: int(v, 8), default=0o600,
        help="the socket's permissions (0600; 0660 lets the process's group in)",
    )  # fmt: skip
    args = p.parse_args(argv)
    logging.basicConfig(
        filename=args.log,
        level=logging.INFO,
        format="%(asctime)s glove-service[%(process)d] %(levelname)s %(message)s",
    )
    sys.setswitchinterval(0.001)  # the heartbeat thread gets the interpreter back quickly
    _watch_gc()
    if not args.no_realtime:
        # Every thread of this process on SCHED_FIFO (below the heartbeat's priority): one
        # preempted by an ordinary process while holding the interpreter (the GIL) or the
        # driver's lock would hold the heartbeat up behind it.
        realtime.realtime_thread(realtime.CLIENT_PRIORITY, quiet=True)
    threading.stack_size(512 * 1024)  # locked memory: small thread stacks
    try:
        service = open_service(
            args.socket,
            bus_number=None if args.sim or args.sim_board else args.bus,
            sim_board=args.sim_board,
            db_path=args.db,
            calibration_dir=args.calibration_dir,
            idle_exit_s=args.idle_exit_s,
            use_realtime=not args.no_realtime,
        )
        if args.socket_mode & ~0o660:
            raise SystemExit("--socket-mode allows at most 0660")
        service.socket_mode = args.socket_mode
        service.listen()
    except GloveBusy as exc:
        log.info("%s", exc)
        return 0
    except (GloveNotFound, GloveError, OSError, UnknownUser, SettingsError) as exc:
        log.error("glove service cannot start: %s", exc)
        return 1
    for signum in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
        signal.signal(signum, lambda *_: service.stop())
    log.info("glove service listening on %s (%s)", args.socket, service.realtime)
    service.serve_forever()
    return 0


if __name__ == "__main__":
    sys.exit(main())
