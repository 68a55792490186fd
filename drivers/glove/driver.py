"""The electrotactile glove driver: register writes, heartbeat, regulation and safety.

The board generates the pulse train; the driver only writes registers: the dot mask of the cell,
each electrode's (phase 1, phase 2) DAC codes, the current clamp and the timing. A background
thread sends the watchdog heartbeat every 20 ms (sleeping on an Event, never busy-waiting), reads
the sensed pulses, regulates each electrode's voltage on its sensed current (skin impedance
drifts), ramps intensity changes and watches for faults. Any fault or an emergency stop sets the
output to zero, latches, and is reported to listeners as a typed event; ``rearm()`` restarts.
"""

from __future__ import annotations

import collections
import dataclasses
import logging
import math
import os
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TypeVar

from drivers.bus import I2CBus
from drivers.cells import Cell, ElectrodeMap, check_cell, electrode_map_for
from drivers.glove import registers as R
from drivers.glove import safety
from drivers.glove.clock import Clock, RealClock
from drivers.glove.dispatch import EventDispatcher, Listener
from drivers.glove.errors import GloveFault, GloveNotFound, StimulationStopped
from drivers.glove.events import (
    CellPresented,
    EmergencyStop,
    FaultEvent,
    FaultKind,
    GloveEvent,
    IntensityChanged,
    Rearmed,
)
from drivers.glove.hv_identification import NOMINAL, HvCalibration, identify_hv
from drivers.glove.link import BoardLink
from drivers.glove.realtime import other_threads_stacks, thread_schedstat
from drivers.glove.settings import StimulationSettings
from drivers.glove.telemetry import TelemetryRecorder

log = logging.getLogger(__name__)

HEARTBEAT_S = 0.02  # five heartbeats per 100 ms watchdog window
LATE_WAKE_S = 0.002
_DIAGNOSE = os.environ.get("FINGEREYE_GLOVE_DIAG") == "1"
DISARM_ATTEMPTS = 3
T = TypeVar("T")


@dataclass
class _ElectrodeState:
    impedance_ohm: float = safety.PROBE_IMPEDANCE_OHM
    measured: bool = False
    codes: tuple[int, int] | None = None
    last_count: int | None = None
    gain: float = 1.0  # the profile's gain for this electrode
    level_ma: float = 0.0  # its ramped level: the intensity's ramp times the gain
    limit_ua: int | None = None  # its ELECTRODE_LIMIT_UA as last written (None: unknown)


class GloveDriver:
    """Drive one glove's stimulator board over an I2C bus (real or simulated)."""

    def __init__(
        self,
        bus: I2CBus,
        settings: StimulationSettings | None = None,
        *,
        address: int = R.DEFAULT_ADDRESS,
        electrode_map: ElectrodeMap | None = None,
        calibration: HvCalibration | None = None,
        clock: Clock | None = None,
        background: bool = True,
        identify_hv_on_open: bool = True,
        loop_setup: Callable[[], object] | None = None,
        heartbeat_s: float = HEARTBEAT_S,
    ) -> None:
        self.link = BoardLink(bus, address)
        self.settings = settings or StimulationSettings()
        self.clock = clock or RealClock()
        self.calibration = calibration
        self.background = background
        self._identify_on_open = identify_hv_on_open
        # run first on the heartbeat thread (the glove service puts it on SCHED_FIFO)
        self._loop_setup = loop_setup
        # The watchdog is written every heartbeat_s; sensing, regulation, the ramp and telemetry
        # run every HEARTBEAT_S (the glove service beats every 5 ms, regulating every 20 ms).
        if not 0.001 <= heartbeat_s <= HEARTBEAT_S:
            raise ValueError(f"heartbeat period {heartbeat_s} s must be 1-20 ms")
        self.heartbeat_s = heartbeat_s
        # beats that took longer than the period: (start, seconds, "service" or "beat")
        self.slow_beats: collections.deque[tuple[float, float, str]] = collections.deque(
            maxlen=1000
        )
        self._service_every = max(1, round(HEARTBEAT_S / heartbeat_s))
        # wakes of the heartbeat thread over 2 ms late, and why (FINGEREYE_GLOVE_DIAG=1 only)
        self.late_wakes: collections.deque[dict[str, object]] = collections.deque(maxlen=5000)
        self._map = electrode_map
        self.identity: R.Identity | None = None
        self._lock = threading.RLock()
        self._stop_flag = threading.Event()  # set by emergency_stop without waiting for the lock
        self._closing = threading.Event()
        self._thread: threading.Thread | None = None
        self._dispatch = EventDispatcher()
        self._latched: FaultEvent | EmergencyStop | None = None
        self._armed = False
        self._opened = False
        self._electrodes: list[_ElectrodeState] = []
        self._target_ma = self.settings.max_current_ma
        self._level_ma = 0.0
        self._ramp_t = 0.0
        self._mask = 0  # the cell's electrodes
        self._board_mask = 0  # what the board pulses (electrodes too weak to balance left out)
        self._cell: Cell = 0
        self._cell_until: float | None = None
        self._heartbeat = 0
        self._telemetry_recorder = TelemetryRecorder(0, 0.0)
        self._sense_limit_ma = 0.0  # a higher limit still valid for readings not yet checked
        self._electrode_limits = False  # the board has ELECTRODE_LIMIT_UA (firmware 1.3+)

    # ----------------------------------------------------------------- life cycle
    def open(self) -> GloveDriver:
        """Check the board's identity, configure it, identify the HV converter, arm."""
        with self._lock:
            ident = R.parse_identity(self._guard(lambda: self.link.read(R.IDENTITY)))
            if ident.who_am_i != R.WHO_AM_I_VALUE:
                raise GloveNotFound(
                    f"device at 0x{self.link.address:02X} is not a Finger-Eye glove "
                    f"(WHO_AM_I 0x{ident.who_am_i:02X})"
                )
            if ident.fw_major != R.FIRMWARE_MAJOR:
                raise GloveNotFound(
                    f"glove firmware {ident.fw_major}.{ident.fw_minor} is not supported "
                    f"(need {R.FIRMWARE_MAJOR}.x)"
                )
            if ident.electrodes not in (6, 8):
                raise GloveNotFound(f"glove reports {ident.electrodes} electrodes (6 or 8)")
            self.identity = ident
            if self._map is None:
                self._map = electrode_map_for(ident.electrodes)
            if self._map.electrode_count != ident.electrodes:
                raise GloveNotFound(
                    f"electrode map has {self._map.electrode_count} electrodes, "
                    f"the glove {ident.electrodes}"
                )
            gains = self.settings.gains_for(ident.electrodes)  # SettingsError: wrong count
            self._electrodes = [_ElectrodeState(gain=g) for g in gains]
            self._electrode_limits = ident.fw_minor >= R.ELECTRODE_LIMITS_SINCE_MINOR
            self._telemetry_recorder = TelemetryRecorder(ident.electrodes, self.clock.now())
            self._guard(self._disarm_board)
            self._guard(lambda: self.link.write(R.FAULT_CLEAR, R.FAULT_CLEAR_KEY))
            if self.calibration is None:
                if self._identify_on_open:
                    self.calibration, _ = identify_hv(self.link, self.clock, serial=ident.serial)
                else:
                    self.calibration = NOMINAL
            self._opened = True
            self._arm()
            self.measure_impedances()  # one sensing pulse each: the first cell is not blind
        if self.background:
            self._thread = threading.Thread(target=self._run, name="glove-heartbeat", daemon=True)
            self._thread.start()
            self._dispatch.start()
        self._dispatch_now()
        return self

    def __enter__(self) -> GloveDriver:
        return self.open() if not self._opened else self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Leave every output at zero and stop the heartbeat (the board's watchdog backs this)."""
        self._closing.set()
        self._stop_flag.set()  # no further heartbeats even if a write below fails
        try:
            with self._lock:
                if self._opened:
                    self._zero_outputs()
                self._armed = False
                self._opened = False
        finally:
            if self._thread is not None and self._thread is not threading.current_thread():
                self._thread.join(timeout=2.0)
            self._thread = None
            self._dispatch.stop()

    # ----------------------------------------------------------------- listeners
    def add_listener(self, callback: Listener) -> None:
        """Receive every event; called from the driver's event thread, so return quickly."""
        self._dispatch.add(callback)

    def remove_listener(self, callback: Listener) -> None:
        self._dispatch.remove(callback)

    def _emit(self, event: GloveEvent) -> None:
        self._dispatch.emit(event)

    def _dispatch_now(self) -> None:
        self._dispatch.flush()

    # ----------------------------------------------------------------- state
    @property
    def electrode_map(self) -> ElectrodeMap:
        if self._map is None:
            raise StimulationStopped("the glove is not open")
        return self._map

    @property
    def fault(self) -> FaultEvent | EmergencyStop | None:
        """What latched the output off, or None when stimulation may run."""
        return self._latched

    @property
    def limit_ma(self) -> float:
        return self.settings.max_current_ma

    @property
    def target_ma(self) -> float:
        return self._target_ma

    @property
    def level_ma(self) -> float:
        """The ramped intensity the electrodes are regulated to now."""
        return self._level_ma

    @property
    def electrode_gains(self) -> tuple[float, ...]:
        """Each electrode's gain (the open glove's)."""
        return tuple(s.gain for s in self._electrodes)

    def electrode_levels_ma(self) -> list[float]:
        """Each electrode's ramped level now: the current it is regulated to when pulsed."""
        return [s.level_ma for s in self._electrodes]

    def impedances_ohm(self) -> list[float]:
        return [s.impedance_ohm for s in self._electrodes]

    def measure_impedances(self) -> list[float | None]:
        """Probe every electrode with one weak pulse and return its impedance (None if unseen).

        The probe never trips the over-current check: on boards with electrode limits it is
        held below the board's clamp, on older ones its voltage keeps it below the clamp even
        at the lowest plausible skin impedance. Electrodes with a gain of 0 are not probed.
        """
        try:
            with self._lock:
                self._require_running()
                n = len(self._electrodes)
                probe_ua, codes = self._probe_plan()
                if not codes:
                    return [None] * n  # too low a limit to probe safely; learnt when pulsing
                probe_mask = sum(1 << e for e in codes)
                before = self.link.read_values(R.PULSE_COUNT)[:n]
                if self._electrode_limits:
                    self._write_electrode_limits(probe_ua)
                self._guard(lambda: self.link.write_amplitudes(codes))
                self._guard(lambda: self.link.write(R.DOT_MASK, probe_mask))
                slot_s = len(codes) * self.settings.pulse_length_us / 1e6
                self.clock.sleep(slot_s + 0.002)  # one slot drives every electrode once
                self._guard(lambda: self.link.write(R.DOT_MASK, 0))
                self._board_mask = 0
                if self._electrode_limits:
                    self._write_electrode_limits()  # back to the ramped levels
                board = R.parse_status(self._guard(lambda: self.link.read(R.STATUS)))
                if board.faults:
                    self._latch(
                        safety.fault_kind(board.faults), board.fault_electrode, "impedance probe"
                    )
                    return [None] * n
                volts = self._guard(lambda: self.link.read_values(R.SENSE_V))
                amps = self._guard(lambda: self.link.read_values(R.SENSE_I))
                after = self._guard(lambda: self.link.read_values(R.PULSE_COUNT))
                self._guard(lambda: self.link.read_values(R.PEAK_I))  # reset the peak hold
                out: list[float | None] = []
                for e, state in enumerate(self._electrodes):
                    state.codes = None
                    state.last_count = after[e]
                    v, a = abs(volts[e]) / 10.0, abs(amps[e]) / 1e6
                    if e not in codes or after[e] == before[e] or a < 2e-6:
                        out.append(None)
                        continue
                    z = min(max(v / a, safety.MIN_IMPEDANCE_OHM), safety.MAX_IMPEDANCE_OHM)
                    state.impedance_ohm = z
                    state.measured = True
                    out.append(z)
                return out
        except GloveFault as exc:
            raise StimulationStopped(f"stimulation is stopped: {exc}") from exc
        finally:
            self._dispatch_now()

    def _probe_plan(self) -> tuple[dict[int, int], dict[int, tuple[int, int]]]:
        """Each probed electrode's limit (uA) and DAC codes; gain-0 electrodes are never probed.

        A board with electrode limits holds the probe at PROBE_MAX_MA (0.25 mA, below any
        perception threshold; less if the electrode's own bound, the intensity limit times its
        gain, is lower) whatever the skin: a sensing pulse, not stimulation. Older boards: the
        probe voltage keeps each electrode below 80 % of its bound even at the lowest plausible
        skin impedance.
        """
        cal = self.calibration or NOMINAL
        limits: dict[int, int] = {}
        codes: dict[int, tuple[int, int]] = {}
        for e, state in enumerate(self._electrodes):
            bound_ma = self.limit_ma * state.gain
            if bound_ma < safety.MIN_PULSE_MA:
                continue
            if self._electrode_limits:
                probe_v = safety.PROBE_V  # held at the limit below: the current cannot follow
                limits[e] = math.floor(min(bound_ma, safety.PROBE_MAX_MA) * 1000.0)
            else:
                probe_v = min(safety.PROBE_V, 0.8 * bound_ma / 1000.0 * safety.PROBE_IMPEDANCE_OHM)
            if probe_v < safety.MIN_PULSE_V:
                continue
            codes[e] = (cal.dac_code_for(probe_v), cal.dac_code_for(-probe_v))
        return limits, codes

    # ----------------------------------------------------------------- stimulation
    def present_cell(self, cell: Cell, duration_s: float | None = None) -> None:
        """Stimulate one braille cell now, for ``duration_s`` (until the next cell if None)."""
        check_cell(cell)
        if duration_s is not None and not duration_s > 0:
            raise ValueError("a cell's duration must be positive")
        try:
            with self._lock:
                self._require_running()
                mask = self.electrode_map.electrode_mask(cell)
                now = self.clock.now()
                self._ramp(now)
                try:
                    self._board_mask = -1  # a new cell always starts a new burst
                    self._write_mask(mask)
                except GloveFault as exc:
                    raise StimulationStopped(f"stimulation is stopped: {exc}") from exc
                self._mask, self._cell = mask, cell
                self._cell_until = None if duration_s is None else now + duration_s
                self._emit(CellPresented(now, cell, mask, duration_s, self._level_ma))
        finally:
            self._dispatch_now()

    def blank(self) -> None:
        """No dots: the board stops pulsing but stays armed."""
        try:
            with self._lock:
                self._mask, self._cell, self._cell_until = 0, 0, None
                if self._latched is None and self._armed:
                    self._guard(lambda: self.link.write(R.DOT_MASK, 0))
                    self._board_mask = 0
        finally:
            self._dispatch_now()

    def present_cells(
        self, cells: Sequence[Cell], cell_s: float, gap_s: float = 0.0
    ) -> list[tuple[float, Cell]]:
        """Present cells one after another, blocking; stops early on a fault or a stop."""
        shown: list[tuple[float, Cell]] = []
        for cell in cells:
            if self._latched is not None:
                break
            self.present_cell(cell, cell_s)
            shown.append((self.clock.now(), cell))
            if self.wait(cell_s):
                break
            if gap_s > 0:
                self.blank()
                if self.wait(gap_s):
                    break
        if self._latched is None:
            self.blank()
        return shown

    def wait(self, seconds: float) -> bool:
        """Let time pass (servicing the board when there is no thread); True if stopped."""
        if self.background:
            end = self.clock.now() + seconds
            while True:
                left = end - self.clock.now()
                if left <= 0 or self._stop_flag.is_set():
                    break
                self._stop_flag.wait(min(left, 0.1))
        else:
            left = seconds
            while left > 1e-12 and not self._stop_flag.is_set():
                step = min(HEARTBEAT_S, left)
                self.clock.sleep(step)
                left -= step
                self.service()
        return self._latched is not None

    # ----------------------------------------------------------------- intensity
    def set_intensity(self, intensity_ma: float, reason: str = "request") -> float:
        """Ask for an intensity; returns the target after clamping (reached by a ramp)."""
        if not math.isfinite(intensity_ma):
            raise ValueError("intensity must be a number of mA")
        try:
            with self._lock:
                self._ramp(self.clock.now())
                limit = self.limit_ma
                self._target_ma = max(0.0, min(float(intensity_ma), limit))
                self._emit(
                    IntensityChanged(
                        self.clock.now(), float(intensity_ma), self._target_ma, limit, reason
                    )
                )
                return self._target_ma
        finally:
            self._dispatch_now()

    def stronger(self, step_ma: float = 0.5) -> float:
        return self.set_intensity(self._target_ma + step_ma, "stronger")

    def weaker(self, step_ma: float = 0.5) -> float:
        return self.set_intensity(self._target_ma - step_ma, "weaker")

    def set_level(self, level: int, levels: int = 10) -> float:
        """Intensity as a level 0..levels of the allowed maximum (spoken numbers)."""
        if not 0 <= level <= levels:
            raise ValueError(f"intensity level {level} is outside 0-{levels}")
        return self.set_intensity(self.limit_ma * level / levels, "level")

    def update_settings(self, settings: StimulationSettings, calibration: bool = False) -> None:
        """New limits (a profile or clinician change); the target is clamped to them.

        ``calibration`` matters to the glove service only (which then allows up to the user's
        clinician ceiling rather than their comfort maximum); in-process the settings apply as
        given.
        """
        try:
            with self._lock:
                gains = settings.gains_for(len(self._electrodes)) if self._electrodes else None
                # Pulses sensed before the change were clamped at the old limit: judge them by it.
                self._sense_limit_ma = max(self._sense_limit_ma, self.limit_ma)
                self.settings = settings
                self._target_ma = min(self._target_ma, self.limit_ma)
                self._level_ma = min(self._level_ma, self.limit_ma)
                for state, gain in zip(self._electrodes, gains or (), strict=False):
                    # A lower gain or limit holds at once; a higher gain ramps from here.
                    state.gain = gain
                    state.level_ma = min(state.level_ma, self._level_ma * gain)
                if self._armed and self._latched is None:
                    # Lower the electrode limits and amplitudes before the board's clamp, or the
                    # next pulse would meet a clamp below its command and read as an over-current.
                    self._board_mask = -1
                    self._write_mask(self._mask)
                    self._write_timing()
                self._emit(
                    IntensityChanged(
                        self.clock.now(),
                        self._target_ma,
                        self._target_ma,
                        self.limit_ma,
                        "settings",
                    )
                )
        finally:
            self._dispatch_now()

    def set_electrode_gains(self, gains: Sequence[float]) -> None:
        """New per-electrode gains (0-1, one per electrode); a raised gain ramps, a lowered one
        holds at once. Raises ``SettingsError`` for a wrong count or value."""
        self.update_settings(dataclasses.replace(self.settings, electrode_gains=tuple(gains)))

    # ----------------------------------------------------------------- stop and re-arm
    def emergency_stop(self, source: str = "api") -> None:
        """Zero the output now; any thread may call it. Latches until ``rearm()``."""
        self._stop_flag.set()
        try:
            with self._lock:
                if self._latched is None or not isinstance(self._latched, EmergencyStop):
                    event = EmergencyStop(self.clock.now(), source)
                    if self._latched is None:
                        self._latched = event
                    self._emit(event)
                self._zero_outputs()
        finally:
            self._dispatch_now()

    def rearm(self) -> None:
        """Clear a latched fault or stop and arm again; intensity ramps up from zero."""
        try:
            self._rearm()
        except GloveFault as exc:
            raise StimulationStopped(f"could not re-arm: {exc}") from exc
        finally:
            self._dispatch_now()

    def _rearm(self) -> None:
        with self._lock:
            if not self._opened:
                raise StimulationStopped("the glove is not open")
            self._stop_flag.clear()
            self._latched = None
            self._guard(self._disarm_board)
            self._guard(lambda: self.link.write(R.FAULT_CLEAR, R.FAULT_CLEAR_KEY))
            board = R.parse_status(self._guard(lambda: self.link.read(R.STATUS)))
            if board.faults:
                self._latch(safety.fault_kind(board.faults), board.fault_electrode, "on re-arm")
                raise StimulationStopped("the board's fault did not clear")
            self._arm()
            self._emit(Rearmed(self.clock.now()))

    # ----------------------------------------------------------------- the service loop
    def _run(self) -> None:
        if self._loop_setup is not None:
            try:
                self._loop_setup()
            except Exception:
                log.exception("glove heartbeat setup failed; running without it")
        period = self.heartbeat_s
        tick = 0
        next_s = self.clock.now() + period
        # On a schedule of deadlines, not "period after the last one": the gaps the board sees
        # stay at the period instead of the period plus each beat's own time.
        diagnose = _DIAGNOSE and self.clock.is_real
        sched = thread_schedstat() if diagnose else None
        while not self._closing.wait(max(0.0, next_s - self.clock.now())):
            tick += 1
            started = self.clock.now()
            if diagnose:
                sched = self._note_late_wake(started - next_s, sched)
            full = tick % self._service_every == 0
            try:
                if full:
                    self.service()
                else:
                    self._beat()
            except Exception as exc:  # never let the safety loop die silently
                log.exception("glove service loop failed")
                with self._lock:
                    self._latch(FaultKind.INTERNAL, None, f"driver error: {exc}")
            next_s += period
            now = self.clock.now()
            if now - started > period:
                self.slow_beats.append((started, now - started, "service" if full else "beat"))
            if diagnose:
                sched = self._note_slow_beat(started, now - started, sched)
            if next_s < now - period:  # stalled (a suspended machine): no burst to catch up
                next_s = now

    def _note_late_wake(
        self, late_s: float, before: tuple[int, int, int] | None
    ) -> tuple[int, int, int] | None:
        """Why a wake came late (``FINGEREYE_GLOVE_DIAG=1``): from the kernel's account of this
        thread, the time it was runnable but not running (another task had the CPU) and how
        often it ran (more than once: it woke, then slept again waiting for the interpreter
        lock); more than 10 ms late, where the other threads stood."""
        now = thread_schedstat()
        if late_s > LATE_WAKE_S and before is not None and now is not None:
            wake: dict[str, object] = {
                "kind": "wake",
                "at_s": round(self.clock.now() - late_s, 4),
                "late_ms": round(late_s * 1000, 2),
                "runqueue_wait_ms": round((now[1] - before[1]) / 1e6, 3),
                "times_run": now[2] - before[2],
            }
            if late_s > 0.010:
                wake["others"] = other_threads_stacks()
            self.late_wakes.append(wake)
        return now

    def _note_slow_beat(
        self, started: float, took_s: float, before: tuple[int, int, int] | None
    ) -> tuple[int, int, int] | None:
        """Why a beat took long (``FINGEREYE_GLOVE_DIAG=1``): as ``_note_late_wake``, for the
        time from the wake to the end of the beat (its writes, its locks)."""
        now = thread_schedstat()
        if took_s > LATE_WAKE_S and before is not None and now is not None:
            self.late_wakes.append(
                {
                    "kind": "beat",
                    "at_s": round(started, 4),
                    "late_ms": round(took_s * 1000, 2),
                    "on_cpu_ms": round((now[0] - before[0]) / 1e6, 3),
                    "runqueue_wait_ms": round((now[1] - before[1]) / 1e6, 3),
                    "times_run": now[2] - before[2],
                    "others": other_threads_stacks(),
                }
            )
        return now

    def _beat(self) -> None:
        """The watchdog heartbeat alone, between two full services."""
        try:
            with self._lock:
                if not self._armed or self._latched is not None or self._stop_flag.is_set():
                    return
                self._heartbeat = (self._heartbeat + 1) & 0xFF
                try:
                    self.link.write(R.HEARTBEAT, self._heartbeat)
                except GloveFault as exc:
                    self._latch(FaultKind(exc.kind), None, str(exc))
        finally:
            self._dispatch_now()

    def service(self) -> None:
        """One heartbeat: watchdog, status, sensing, regulation, ramp, telemetry."""
        try:
            with self._lock:
                if not self._armed or self._latched is not None or self._stop_flag.is_set():
                    return
                try:
                    self._service_locked()
                except GloveFault as exc:
                    if self._latched is None:  # _guard may have latched it already
                        self._latch(FaultKind(exc.kind), None, str(exc))
        finally:
            self._dispatch_now()

    def _service_locked(self) -> None:
        now = self.clock.now()
        self._heartbeat = (self._heartbeat + 1) & 0xFF
        self.link.write(R.HEARTBEAT, self._heartbeat)
        board = R.parse_status(self.link.read(R.STATUS))
        if board.faults or not board.status & R.Status.ARMED:
            kind = safety.fault_kind(board.faults) if board.faults else FaultKind.INTERNAL
            self._latch(kind, board.fault_electrode, "reported by the board")
            return
        if self._board_mask > 0:
            self._sense(now)
            if self._latched is not None:
                return
        self._ramp(now)
        if self._cell_until is not None and now >= self._cell_until:
            self._mask, self._cell, self._cell_until = 0, 0, None
        self._write_mask(self._mask)
        self._telemetry(now)

    def _sense(self, now: float) -> None:
        n = len(self._electrodes)
        volts = self.link.read_values(R.SENSE_V)[:n]
        amps = self.link.read_values(R.SENSE_I)[:n]
        peaks = self.link.read_values(R.PEAK_I)[:n]
        counts = self.link.read_values(R.PULSE_COUNT)[:n]
        try:
            self._check_sensed(volts, amps, peaks, counts)
        finally:
            self._sense_limit_ma = 0.0  # the peak hold is cleared: back to the current limit

    def _check_sensed(
        self, volts: list[int], amps: list[int], peaks: list[int], counts: list[int]
    ) -> None:
        for e, state in enumerate(self._electrodes):
            if state.last_count is None:
                state.last_count = counts[e]
                continue
            new = (counts[e] - state.last_count) & 0xFFFF
            state.last_count = counts[e]
            if not new:
                continue
            v, ma, peak_ma = volts[e] / 10.0, amps[e] / 1000.0, peaks[e] / 1000.0
            limit = max(self.limit_ma, self._sense_limit_ma)
            why = safety.implausible_reading(v, ma, peak_ma, limit)
            if why:
                self._latch(FaultKind.IMPLAUSIBLE, e, why)
                return
            if abs(ma) > 0.02 and abs(v) > 0.5:
                z = abs(v) / (abs(ma) / 1000.0)
                state.impedance_ohm = min(
                    max(z, safety.MIN_IMPEDANCE_OHM), safety.MAX_IMPEDANCE_OHM
                )
                state.measured = True
            self._telemetry_recorder.add(e, new, ma, v, peak_ma)

    def _telemetry(self, now: float) -> None:
        record = self._telemetry_recorder.roll(now)
        if record is not None:
            self._emit(record)

    # ----------------------------------------------------------------- internals
    def _require_running(self) -> None:
        if not self._opened:
            raise StimulationStopped("the glove is not open")
        if self._latched is not None:
            raise StimulationStopped(f"stimulation is stopped: {_describe(self._latched)}")

    def _guard(self, action: Callable[[], T]) -> T:
        """Run a bus action; a bus failure latches a fault (output to zero) and re-raises."""
        try:
            return action()
        except GloveFault as exc:
            self._latch(FaultKind(exc.kind), None, str(exc))
            raise

    def _latch(self, kind: FaultKind, electrode: int | None, detail: str) -> None:
        self._stop_flag.set()
        event = FaultEvent(self.clock.now(), kind, electrode, detail)
        if self._latched is None:
            self._latched = event
        self._emit(event)
        log.warning("glove fault %s (electrode %s): %s", kind, electrode, detail)
        self._zero_outputs()

    def _zero_outputs(self) -> None:
        """Disarm and clear the mask, retrying; if the bus is dead the watchdog zeroes it."""
        self._armed = False
        self._mask, self._cell, self._cell_until = 0, 0, None
        for attempt in range(DISARM_ATTEMPTS):
            try:
                self._disarm_board()
                return
            except GloveFault as exc:
                log.warning("disarm attempt %d failed: %s", attempt + 1, exc)
                if attempt:
                    self.clock.sleep(0.001)
        log.error("could not disarm the glove; its watchdog stops the output within 100 ms")

    def _disarm_board(self) -> None:
        self.link.write(R.ARM, 0)
        self.link.write(R.DOT_MASK, 0)
        self._board_mask = 0

    def _arm(self) -> None:
        self._write_timing()
        # The pulse counters now: the very first pulses after arming are sensed (an electrode's
        # first pulse is the one that learns its impedance).
        counts = self._guard(lambda: self.link.read_values(R.PULSE_COUNT))
        for e, state in enumerate(self._electrodes):
            state.codes = None
            state.last_count = counts[e]
            state.level_ma = 0.0
        if self._electrode_limits:
            self._write_electrode_limits(force=True)  # zero: the board holds the soft start too
        self._level_ma = 0.0  # soft start: every arm ramps up from zero
        self._ramp_t = self.clock.now()
        self._target_ma = min(self._target_ma, self.limit_ma)
        self._guard(lambda: self.link.write(R.ARM, R.ARM_KEY))
        self._heartbeat = (self._heartbeat + 1) & 0xFF
        self._guard(lambda: self.link.write(R.HEARTBEAT, self._heartbeat))
        self._armed = True
        self._telemetry_recorder.restart(self.clock.now())

    def _write_timing(self) -> None:
        s = self.settings
        limit_ua = math.floor(s.max_current_ma * 1000.0)
        self._guard(lambda: self.link.write(R.CURRENT_LIMIT_UA, limit_ua))
        self._guard(lambda: self.link.write(R.PHASE_WIDTH_US, s.phase_width_us))
        self._guard(lambda: self.link.write(R.PULSE_RATE_HZ, s.pulse_rate_hz))
        self._guard(lambda: self.link.write(R.BURST_PULSES, s.burst_pulses))
        self._guard(lambda: self.link.write(R.BURST_RATE_HZ, s.burst_rate_hz))

    def _ramp(self, now: float) -> None:
        elapsed_s = now - self._ramp_t
        self._level_ma = safety.ramp_toward(self._level_ma, self._target_ma, elapsed_s)
        for state in self._electrodes:
            state.level_ma = safety.electrode_level_ma(
                state.level_ma, self._level_ma * state.gain, elapsed_s
            )
        self._ramp_t = now

    def _write_electrode_limits(
        self, limits_ua: dict[int, int] | None = None, force: bool = False
    ) -> None:
        """Set each electrode's own clamp on the board: its ramped level (or ``limits_ua``).

        So the board itself holds every electrode at its level times its gain, whatever the
        skin does and whatever voltage a pulse to learn the impedance uses.
        """
        board_ua = math.floor(self.limit_ma * 1000.0)  # CURRENT_LIMIT_UA
        wanted = []
        for e, state in enumerate(self._electrodes):
            if limits_ua is not None:
                ua = limits_ua.get(e, 0)
            else:
                level = min(state.level_ma, self.limit_ma * state.gain)
                ua = math.floor(level * 1000.0)
            if limits_ua is not None or not state.measured:
                # A pulse whose impedance is unknown may meet its limit: keep that limit below
                # the board's clamp, where being held is regulation, not an over-current fault.
                ua = min(ua, board_ua - 1)
            wanted.append(max(0, ua))
        known = [state.limit_ua for state in self._electrodes]
        if not force and wanted == known:
            return
        for state in self._electrodes:
            state.limit_ua = None  # unknown until the write succeeded
        self._guard(lambda: self.link.write(R.ELECTRODE_LIMIT_UA, *wanted))
        for w, state in zip(wanted, self._electrodes, strict=True):
            state.limit_ua = w

    def _write_codes(self, mask: int) -> int:
        """Write the electrodes' DAC codes for the cell's mask; returns the mask to pulse.

        Electrodes whose plateau would be below MIN_PULSE_V are left out of the board's mask.
        """
        cal = self.calibration or NOMINAL
        changed: dict[int, tuple[int, int]] = {}
        board_mask = 0
        for e, state in enumerate(self._electrodes):
            level = min(state.level_ma, self.limit_ma * state.gain)
            if not mask >> e & 1 or level < safety.MIN_PULSE_MA:
                continue  # a gain of 0 is never pulsed
            volts = safety.plateau_voltage_v(level, state.impedance_ohm)
            if not state.measured:
                if level < safety.LEARN_MIN_MA:
                    continue
                # A weak pulse to learn its impedance; the electrode's own limit on the board
                # holds its current at the ramped level.
                volts = max(volts, safety.MIN_PULSE_V)
            if volts < safety.MIN_PULSE_V:
                continue
            board_mask |= 1 << e
            codes = (cal.dac_code_for(volts), cal.dac_code_for(-volts))
            if codes != state.codes:
                changed[e] = codes
        if changed:
            self._guard(lambda: self.link.write_amplitudes(changed))
            for e, codes in changed.items():
                self._electrodes[e].codes = codes
        return board_mask

    def _write_mask(self, cell_mask: int) -> None:
        if self._electrode_limits:
            self._write_electrode_limits()  # before the codes: a lower limit holds at once
        board_mask = self._write_codes(cell_mask)
        if board_mask != self._board_mask:
            self._guard(lambda: self.link.write(R.DOT_MASK, board_mask))
            self._board_mask = board_mask


def _describe(event: FaultEvent | EmergencyStop) -> str:
    if isinstance(event, EmergencyStop):
        return f"emergency stop ({event.source})"
    where = f" on electrode {event.electrode}" if event.electrode is not None else ""
    return f"{event.kind.value} fault{where}: {event.detail}"
