"""A simulator of the stimulator board behind the I2CBus Protocol: register file and firmware.

It is what runs when no I2C bus exists. It checks the PEC of every write, keeps the watchdog,
schedules the pulse train itself (the driver only writes registers), senses each pulse, raises
and latches faults, and renders the electrode trace of any window from its pulse schedule.
Faults can be injected at given times for tests and demos.
"""

from __future__ import annotations

import collections
import errno
import math
import random
import threading
from collections.abc import Sequence
from dataclasses import dataclass

from drivers.glove import registers as R
from drivers.glove.clock import Clock, RealClock
from drivers.glove.pec import read_pec, write_pec
from drivers.glove.physics import (
    OPEN_CAPACITANCE_F,
    OPEN_RESISTANCE_OHM,
    SHORT_RESISTANCE_OHM,
    ElectrodeLoad,
    HvConverterModel,
    PulseSense,
    PulseWave,
    pulse_sense,
    pulse_wave,
)
from drivers.glove.ring import IntRing
from drivers.glove.schedule import Segment, ceil_tick, stretched_periods
from drivers.glove.settings import INTERPHASE_GAP_US, OPAMP_LIMIT_MA, PULSE_TAIL_US

INJECTABLE = ("open", "short", "overcurrent", "i2c", "crc", "watchdog", "sensor", "recover")
LOAD_FAULTS = ("open", "short", "overcurrent", "recover")
OVERCURRENT_IMPEDANCE_FACTOR = 0.25  # a sudden drop, as with sweat under pressure
MAX_PULSE_US = 2 * 500 + INTERPHASE_GAP_US + PULSE_TAIL_US


@dataclass(frozen=True)
class PulseRecord:
    start_us: int
    electrode: int
    wave: PulseWave


@dataclass(frozen=True)
class _Injection:
    kind: str
    at_us: int
    until_us: float
    electrode: int | None


def _default_loads(count: int, seed: int) -> list[ElectrodeLoad]:
    rng = random.Random(seed)
    return [
        ElectrodeLoad(rng.uniform(18_000, 30_000), rng.uniform(0.2e-9, 0.4e-9))
        for _ in range(count)
    ]


LONG_GAP_US = 8_000  # heartbeat gaps whose end time is kept (long_gaps)


class GloveSimulator:
    """The board's firmware and analogue side; satisfies :class:`drivers.bus.I2CBus`."""

    def __init__(
        self,
        clock: Clock | None = None,
        *,
        address: int = R.DEFAULT_ADDRESS,
        electrodes: int = 6,
        serial: int = 0x00F1E7E0,
        converter: HvConverterModel | None = None,
        loads: Sequence[ElectrodeLoad] | None = None,
        sweat_drop: float = 0.25,
        sweat_tau_s: float = 300.0,
        seed: int = 1,
        firmware_latency_us: int = 20,
        firmware_minor: int = 3,
        record_s: float | None = None,
    ) -> None:
        if electrodes not in (6, 8):
            raise ValueError("a glove has 6 or 8 electrodes")
        self.clock = clock or RealClock()
        self.address = address
        self.electrodes = electrodes
        self.identity = R.Identity(
            R.WHO_AM_I_VALUE, R.FIRMWARE_MAJOR, firmware_minor, electrodes, serial & 0xFFFFFFFF
        )
        self.has_electrode_limits = firmware_minor >= R.ELECTRODE_LIMITS_SINCE_MINOR
        self.converter = converter or HvConverterModel()
        self.loads = list(loads) if loads is not None else _default_loads(electrodes, seed)
        if len(self.loads) != electrodes:
            raise ValueError("one load per electrode")
        self.sweat_drop = sweat_drop
        self.sweat_tau_s = sweat_tau_s
        self.latency_us = firmware_latency_us
        self._rng = random.Random(seed)
        self._lock = threading.RLock()
        self._t0_us = self._now_us()
        self._processed_us = self._t0_us
        self.transactions = 0
        # Firmware state.
        self.armed = False
        self.mode = R.Mode.STIMULATE
        self.faults = R.FaultFlag(0)
        self.fault_electrode: int | None = None
        self.fault_time_s: float | None = None
        self._last_heartbeat_us = self._t0_us
        self._last_heartbeat_value: int | None = None
        # the longest time between heartbeats while armed: the margin left to the 100 ms
        # watchdog, as the board sees it (benchmarks report it)
        self.max_heartbeat_gap_us = 0
        # every such gap (the latest million: 1.4 hours of 5 ms heartbeats), and the watchdog's
        # trips
        self.heartbeat_gaps_us = IntRing(1_000_000)
        self.watchdog_trips = 0
        # (when it ended, µs) of each gap over 8 ms: benchmarks set them against the machine's
        # own pauses (benchmarks.vm_pauses)
        self.long_gaps: collections.deque[tuple[float, int]] = collections.deque(maxlen=5000)
        self.phase_width_us = 100
        self.pulse_rate_hz = 350
        self.burst_pulses = 6
        self.burst_rate_hz = 15
        self.current_limit_ua = 0
        self.dot_mask = 0
        self.hv_dac = R.DAC_MID_CODE
        self.amp = [R.DAC_MID_CODE] * (2 * R.MAX_ELECTRODES)
        # Each electrode's own clamp; at power-up the board's clamp alone limits.
        self.electrode_limit_ua = [int(OPAMP_LIMIT_MA * 1000)] * R.MAX_ELECTRODES
        self._sense_v = [0.0] * R.MAX_ELECTRODES
        self._sense_a = [0.0] * R.MAX_ELECTRODES
        self._peak_a = [0.0] * R.MAX_ELECTRODES
        self._count = [0] * R.MAX_ELECTRODES
        self.segments: list[Segment] = []
        self._live = 0  # index of the first segment that may still have unprocessed pulses
        # How much of the schedule (what flowed) is kept. None: all of it (tests and the
        # sim_board process, whose clients ask for any window). Else the last ``record_s``
        # seconds and whatever a client holds (``hold_record``): the glove service reads for
        # hours, and its record must not grow with the time it runs.
        self.record_s = record_s
        self.record_from_us = -math.inf  # the record is complete from here on (nothing forgotten)
        self._holds: dict[int, tuple[int, float]] = {}  # token -> (from_us, until_us)
        self._next_hold = 0
        self._appended = 0
        self._injections: list[_Injection] = []
        self._crc_pending: list[_Injection] = []

    # ----------------------------------------------------------------- time and injection
    def _now_us(self) -> int:
        return round(self.clock.now() * 1e6)

    def inject(
        self,
        kind: str,
        at_s: float,
        electrode: int | None = None,
        duration_s: float | None = None,
    ) -> None:
        """Make something go wrong at ``at_s`` on the board's clock.

        ``open``/``short``/``overcurrent``: the electrode's load changes (all electrodes when
        ``electrode`` is None); ``recover`` restores normal contact. ``i2c``: the next transaction
        fails (every transaction for ``duration_s`` if given: a dead bus). ``crc``: the next
        transfer is corrupted on the wire.
        ``watchdog``: heartbeats are lost for ``duration_s`` (0.3 s). ``sensor``: the current
        sense reads an impossible value from then on.
        """
        if kind not in INJECTABLE:
            raise ValueError(f"unknown fault {kind!r}; one of {', '.join(INJECTABLE)}")
        at_us = round(at_s * 1e6)
        default = {"watchdog": 0.3}.get(kind)
        span = duration_s if duration_s is not None else default
        until = math.inf if span is None else at_us + span * 1e6
        item = _Injection(kind, at_us, until, electrode)
        with self._lock:
            if kind == "crc" or (kind == "i2c" and duration_s is None):
                self._crc_pending.append(item)
            else:
                self._injections.append(item)

    def _active(self, kind: str, t_us: int) -> bool:
        return any(j.kind == kind and j.at_us <= t_us < j.until_us for j in self._injections)

    def load_at(self, electrode: int, t_us: int) -> ElectrodeLoad:
        """The electrode-skin load at a time: sweat drift, then any injected contact fault."""
        base = self.loads[electrode]
        elapsed_s = max(0.0, (t_us - self._t0_us) / 1e6)
        factor = 1.0 - self.sweat_drop * (1.0 - math.exp(-elapsed_s / self.sweat_tau_s))
        load = ElectrodeLoad(base.resistance_ohm * factor, base.capacitance_f)
        for j in self._injections:
            if j.kind not in LOAD_FAULTS or j.at_us > t_us:
                continue
            if j.electrode is not None and j.electrode != electrode:
                continue
            if j.kind == "recover":
                load = ElectrodeLoad(base.resistance_ohm * factor, base.capacitance_f)
            elif j.kind == "open":
                load = ElectrodeLoad(OPEN_RESISTANCE_OHM, OPEN_CAPACITANCE_F)
            elif j.kind == "short":
                load = ElectrodeLoad(SHORT_RESISTANCE_OHM, base.capacitance_f)
            else:
                load = ElectrodeLoad(
                    base.resistance_ohm * factor * OVERCURRENT_IMPEDANCE_FACTOR, base.capacitance_f
                )
        return load

    # ----------------------------------------------------------------- the I2CBus Protocol
    def _enter(self, i2c_addr: int) -> int:
        now = self._now_us()
        self.transactions += 1
        if i2c_addr != self.address:
            raise OSError(errno.ENXIO, f"no device at I2C address 0x{i2c_addr:02X}")
        self._advance(now)
        if self._active("i2c", now) or self._take_once("i2c", now):
            raise OSError(errno.EREMOTEIO, "Remote I/O error")
        return now

    def _take_once(self, kind: str, now: int) -> bool:
        for j in self._crc_pending:
            if j.kind == kind and j.at_us <= now:
                self._crc_pending.remove(j)
                return True
        return False

    def write_i2c_block_data(
        self, i2c_addr: int, register: int, data: Sequence[int], force: bool | None = None
    ) -> None:
        if len(data) > R.MAX_BLOCK_BYTES:
            raise ValueError("Data length cannot exceed 32 bytes")
        with self._lock:
            now = self._enter(i2c_addr)
            frame = [int(b) & 0xFF for b in data]
            if self._take_once("crc", now) and frame:
                frame[0] ^= 0x10  # one bit flipped on the wire
            if len(frame) < 2 or write_pec(i2c_addr, register, frame[:-1]) != frame[-1]:
                self._fault(R.FaultFlag.CRC, None, now)
                return
            self._write(register, frame[:-1], now)

    def read_i2c_block_data(
        self, i2c_addr: int, register: int, length: int, force: bool | None = None
    ) -> list[int]:
        if length > R.MAX_BLOCK_BYTES:
            raise ValueError("Desired block length over 32 bytes")
        with self._lock:
            now = self._enter(i2c_addr)
            payload = self._read(register, now)
            stream = [*payload, read_pec(i2c_addr, register, payload)]
            if self._take_once("crc", now):
                stream[0] ^= 0x04
            stream.extend([0xFF] * max(0, length - len(stream)))
            return stream[:length]

    def read_byte_data(self, i2c_addr: int, register: int, force: bool | None = None) -> int:
        with self._lock:
            now = self._enter(i2c_addr)
            return self._read(register, now)[0]

    def write_byte_data(
        self, i2c_addr: int, register: int, value: int, force: bool | None = None
    ) -> None:
        # A write without PEC is a corrupted write as far as the firmware is concerned.
        with self._lock:
            now = self._enter(i2c_addr)
            self._fault(R.FaultFlag.CRC, None, now)

    def write_byte(self, i2c_addr: int, value: int, force: bool | None = None) -> None:
        with self._lock:
            self._enter(i2c_addr)

    def close(self) -> None:
        """Closing the bus does not stop the board: its watchdog does."""

    # ----------------------------------------------------------------- firmware: registers
    def _read(self, register: int, now: int) -> list[int]:
        reg = R.BY_ADDRESS.get(register)
        if reg is R.ELECTRODE_LIMIT_UA and not self.has_electrode_limits:
            reg = None  # older firmware: an unknown register, NACKed
        if reg is None or "r" not in reg.access:
            raise OSError(errno.EREMOTEIO, f"register 0x{register:02X} is not readable")
        n = R.MAX_ELECTRODES
        sensor_broken = self._active("sensor", now)
        if reg is R.IDENTITY:
            return R.identity_bytes(self.identity)
        if reg is R.WATCHDOG_MS:
            return [100]
        if reg is R.STATUS:
            status = R.Status(0)
            if self.armed:
                status |= R.Status.ARMED
                if self.dot_mask:
                    status |= R.Status.PULSING
            if self.faults:
                status |= R.Status.FAULT
            if self.mode == R.Mode.HV_TEST:
                status |= R.Status.HV_TEST
            fe = R.NO_ELECTRODE if self.fault_electrode is None else self.fault_electrode
            return [int(status), *int(self.faults).to_bytes(2, "little"), fe]
        if reg is R.ARM:
            return [1 if self.armed else 0]
        if reg is R.MODE:
            return [int(self.mode)]
        if reg is R.HV_SENSE_MV:
            v = 0.0
            if self.mode == R.Mode.HV_TEST:
                v = self.converter.output_v(self.hv_dac) + self._rng.gauss(0.0, 0.02)
            return reg.encode([round(v * 1000)])
        if reg is R.SENSE_V:
            return reg.encode([_clip16(round(v * 10)) for v in self._sense_v])
        if reg is R.SENSE_I:
            if sensor_broken:
                return reg.encode([32000] * n)
            return reg.encode([_clip16(round(a * 1e6)) for a in self._sense_a])
        if reg is R.PEAK_I:
            peaks = [min(65535, round(a * 1e6)) for a in self._peak_a]
            self._peak_a = [0.0] * n
            return reg.encode(peaks)
        if reg is R.PULSE_COUNT:
            return reg.encode([c & 0xFFFF for c in self._count])
        if reg is R.ELECTRODE_LIMIT_UA:
            return reg.encode(self.electrode_limit_ua)
        values = {
            R.PHASE_WIDTH_US: self.phase_width_us,
            R.PULSE_RATE_HZ: self.pulse_rate_hz,
            R.BURST_PULSES: self.burst_pulses,
            R.BURST_RATE_HZ: self.burst_rate_hz,
            R.CURRENT_LIMIT_UA: self.current_limit_ua,
            R.DOT_MASK: self.dot_mask,
            R.HV_DAC: self.hv_dac,
        }
        if reg in values:
            return reg.encode([values[reg]])
        raise OSError(errno.EREMOTEIO, f"register {reg.name} has no read path")

    def _write(self, register: int, payload: list[int], now: int) -> None:
        if R.AMP.address <= register < R.AMP.address + R.AMP.size:
            self._write_amp(register, payload, now)
            return
        limits = R.ELECTRODE_LIMIT_UA
        if limits.address <= register < limits.address + limits.size:
            if not self.has_electrode_limits:
                raise OSError(errno.EREMOTEIO, f"no register 0x{register:02X}")
            self._write_electrode_limits(register, payload, now)
            return
        reg = R.BY_ADDRESS.get(register)
        if reg is None:
            raise OSError(errno.EREMOTEIO, f"no register 0x{register:02X}")
        if "w" not in reg.access:
            self._fault(R.FaultFlag.CONFIG, None, now)
            return
        if len(payload) != reg.size:
            self._fault(R.FaultFlag.CONFIG, None, now)
            return
        value = reg.decode(payload)[0]
        if reg is R.HEARTBEAT:
            if value != self._last_heartbeat_value and not self._active("watchdog", now):
                if self.armed:
                    gap_us = now - self._last_heartbeat_us
                    self.max_heartbeat_gap_us = max(self.max_heartbeat_gap_us, gap_us)
                    self.heartbeat_gaps_us.append(gap_us)
                    if gap_us > LONG_GAP_US:
                        self.long_gaps.append((now / 1e6, gap_us))
                self._last_heartbeat_value = value
                self._last_heartbeat_us = now
        elif reg is R.ARM:
            if value == R.ARM_KEY:
                self._arm(now)
            else:
                self._disarm(now)
        elif reg is R.FAULT_CLEAR:
            if value == R.FAULT_CLEAR_KEY and not self.armed:
                self.faults = R.FaultFlag(0)
                self.fault_electrode = None
                self.fault_time_s = None
        elif reg is R.MODE:
            if value not in (0, 1) or (self.armed and value == R.Mode.HV_TEST):
                self._fault(R.FaultFlag.CONFIG, None, now)
            else:
                self.mode = R.Mode(value)
        elif reg is R.HV_DAC:
            if value > R.DAC_MAX_CODE:
                self._fault(R.FaultFlag.CONFIG, None, now)
            else:
                self.hv_dac = value
        elif reg is R.DOT_MASK:
            if value >> self.electrodes:
                self._fault(R.FaultFlag.CONFIG, None, now)
            else:
                self.dot_mask = value
                self._reschedule(now, new_burst=True)
        else:
            self._write_setting(reg, value, now)

    def _write_setting(self, reg: R.Register, value: int, now: int) -> None:
        ok = {
            R.PHASE_WIDTH_US: 50 <= value <= 500 and value % 10 == 0,
            R.PULSE_RATE_HZ: 1 <= value <= 1000,
            R.BURST_PULSES: 1 <= value <= 20,
            R.BURST_RATE_HZ: 1 <= value <= 100,
            R.CURRENT_LIMIT_UA: 0 <= value <= int(OPAMP_LIMIT_MA * 1000),
        }.get(reg, False)
        if not ok:
            self._fault(R.FaultFlag.CONFIG, None, now)
            return
        current = {
            R.PHASE_WIDTH_US: self.phase_width_us,
            R.PULSE_RATE_HZ: self.pulse_rate_hz,
            R.BURST_PULSES: self.burst_pulses,
            R.BURST_RATE_HZ: self.burst_rate_hz,
            R.CURRENT_LIMIT_UA: self.current_limit_ua,
        }[reg]
        if value == current:
            return  # rewriting a setting unchanged does not disturb the pulse train
        if reg is R.PHASE_WIDTH_US:
            self.phase_width_us = value
        elif reg is R.PULSE_RATE_HZ:
            self.pulse_rate_hz = value
        elif reg is R.BURST_PULSES:
            self.burst_pulses = value
        elif reg is R.BURST_RATE_HZ:
            self.burst_rate_hz = value
        else:
            self.current_limit_ua = value
            self._reschedule(now, new_burst=False)
            return
        self._reschedule(now, new_burst=True)

    def _write_amp(self, register: int, payload: list[int], now: int) -> None:
        # Electrode e's (phase 1, phase 2) codes live at AMP + 4e; one write may cover several
        # electrodes and is applied atomically, so a pulse never mixes old and new phases.
        offset = register - R.AMP.address
        if offset % 4 or not payload or len(payload) % 4:
            self._fault(R.FaultFlag.CONFIG, None, now)
            return
        first = offset // 4
        codes = R.AMP.decode(payload)
        pairs = list(zip(codes[0::2], codes[1::2], strict=True))
        if first + len(pairs) > self.electrodes or any(
            p > R.DAC_MAX_CODE or n > p for p, n in pairs
        ):
            self._fault(R.FaultFlag.CONFIG, None, now)
            return
        for k, (p, n) in enumerate(pairs):
            self.amp[2 * (first + k)] = p
            self.amp[2 * (first + k) + 1] = n
        self._reschedule(now, new_burst=False)

    def _write_electrode_limits(self, register: int, payload: list[int], now: int) -> None:
        # Like AMP: a write may cover consecutive electrodes and is applied atomically.
        offset = register - R.ELECTRODE_LIMIT_UA.address
        if offset % 2 or not payload or len(payload) % 2:
            self._fault(R.FaultFlag.CONFIG, None, now)
            return
        first = offset // 2
        values = R.ELECTRODE_LIMIT_UA.decode(payload)
        if first + len(values) > self.electrodes or any(
            v > int(OPAMP_LIMIT_MA * 1000) for v in values
        ):
            self._fault(R.FaultFlag.CONFIG, None, now)
            return
        changed = False
        for k, value in enumerate(values):
            changed |= self.electrode_limit_ua[first + k] != value
            self.electrode_limit_ua[first + k] = value
        if changed:
            self._reschedule(now, new_burst=False)

    # ----------------------------------------------------------------- firmware: behaviour
    def _arm(self, now: int) -> None:
        if self.faults or self.mode != R.Mode.STIMULATE:
            return  # latched: arming needs FAULT_CLEAR first
        if not self.armed:
            self.armed = True
            self._last_heartbeat_us = now
            self._reschedule(now, new_burst=True)

    def _disarm(self, now: int) -> None:
        self.armed = False
        self._close_segment(now)

    def _fault(self, flag: R.FaultFlag, electrode: int | None, t_us: int) -> None:
        if not self.faults:
            self.fault_electrode = electrode
            self.fault_time_s = t_us / 1e6
        self.faults |= flag
        self._disarm(t_us)

    # ----------------------------------------------------------------- the record's extent
    def hold_record(self, from_s: float) -> int:
        """Keep everything that flowed from ``from_s`` on until ``release_record``."""
        with self._lock:
            self._next_hold += 1
            self._holds[self._next_hold] = (math.floor(from_s * 1e6), math.inf)
            return self._next_hold

    def release_record(self, token: int) -> None:
        """Let a hold go; what it kept stays askable for ``record_s`` more seconds."""
        with self._lock:
            held = self._holds.get(token)
            if held is not None and self.record_s is not None:
                self._holds[token] = (held[0], self._now_us() + self.record_s * 1e6)

    def _forget(self, now_us: int) -> None:
        """Drop the segments wholly before the kept window (only ones already sensed)."""
        if self.record_s is None:
            return
        horizon = now_us - round(self.record_s * 1e6)
        for token, (from_us, until_us) in list(self._holds.items()):
            if until_us <= now_us:
                del self._holds[token]
            else:
                horizon = min(horizon, from_us)
        n, complete_from = 0, self.record_from_us
        while n < self._live:
            seg = self.segments[n]
            if seg.end_us + seg.pulse_us > horizon:
                break
            complete_from = max(complete_from, seg.end_us + seg.pulse_us)
            n += 1
        if n:
            del self.segments[:n]
            self._live -= n
            self.record_from_us = complete_from

    def _close_segment(self, t_us: int) -> None:
        if self.segments and self.segments[-1].end_us == math.inf:
            self.segments[-1].end_us = t_us

    def _reschedule(self, now: int, new_burst: bool) -> None:
        current = self.segments[-1] if self.segments else None
        running = current is not None and current.end_us == math.inf
        self._close_segment(now)
        if not self.armed or not self.dot_mask:
            return
        order = tuple(e for e in range(self.electrodes) if self.dot_mask >> e & 1)
        pulse_us = 2 * self.phase_width_us + INTERPHASE_GAP_US + PULSE_TAIL_US
        period, burst_period = stretched_periods(
            len(order), pulse_us, self.pulse_rate_hz, self.burst_pulses, self.burst_rate_hz
        )
        if running and current is not None and not new_burst:
            anchor = current.anchor_us
        else:
            # A pulse still running (from any recent segment) completes before the new burst.
            busy_until = now
            for seg in reversed(self.segments):
                if seg.end_us + MAX_PULSE_US <= now:
                    break  # segments end in order: none earlier can still be pulsing
                if seg.end_us + seg.pulse_us > now:
                    busy_until = max(busy_until, seg.in_progress_end_us(now))
            anchor = ceil_tick(max(now + self.latency_us, busy_until))
        out = self.converter.output_v
        self._appended += 1
        if self._appended % 64 == 0:
            self._forget(now)
        self.segments.append(
            Segment(
                start_us=now,
                end_us=math.inf,
                anchor_us=anchor,
                order=order,
                v_pos=tuple(out(self.amp[2 * e]) for e in range(R.MAX_ELECTRODES)),
                v_neg=tuple(out(self.amp[2 * e + 1]) for e in range(R.MAX_ELECTRODES)),
                phase_width_us=self.phase_width_us,
                pulse_us=pulse_us,
                period_us=period,
                burst_pulses=self.burst_pulses,
                burst_period_us=burst_period,
                limit_a=self.current_limit_ua / 1e6,
                electrode_limit_a=(
                    tuple(ua / 1e6 for ua in self.electrode_limit_ua)
                    if self.has_electrode_limits
                    else ()
                ),
            )
        )

    def wave_of(self, segment: Segment, start_us: int, electrode: int) -> PulseWave:
        return pulse_wave(
            segment.v_pos[electrode],
            segment.v_neg[electrode],
            self.load_at(electrode, start_us),
            segment.clamp_a(electrode),
            segment.phase_width_us,
            self.converter.slew_v_per_us,
            self.converter.rail_v,
        )

    def sense_of(self, segment: Segment, start_us: int, electrode: int) -> PulseSense:
        """What the firmware senses of a pulse (no waveform: nothing of NumPy)."""
        return pulse_sense(
            segment.v_pos[electrode],
            segment.v_neg[electrode],
            self.load_at(electrode, start_us),
            segment.clamp_a(electrode),
            segment.phase_width_us,
            self.converter.slew_v_per_us,
            self.converter.rail_v,
        )

    def _advance(self, now: int) -> None:
        """Run the firmware up to ``now``: sense pulses, detect faults, expire the watchdog."""
        if self.armed:
            expiry = self._last_heartbeat_us + 100_000
            if expiry <= now:
                self._sense_until(expiry)
                if self.armed:
                    self.watchdog_trips += 1
                    self._fault(R.FaultFlag.WATCHDOG, None, expiry)
        self._sense_until(now)

    def _sense_until(self, until_us: int) -> None:
        lo = self._processed_us
        if until_us <= lo:
            return
        i = self._live
        while i < len(self.segments):
            seg = self.segments[i]
            pw = seg.phase_width_us
            # Pulses whose sense instant (end of phase 1) falls in (lo, until].
            for start, e in seg.pulses(lo - pw + 1, until_us - pw + 1):
                wave = self.sense_of(seg, start, e)
                self._sense_v[e] = wave.sense_v
                self._sense_a[e] = wave.sense_a
                self._peak_a[e] = max(self._peak_a[e], wave.peak_a)
                self._count[e] += 1
                flag = self._pulse_fault(seg, e, wave)
                if flag:
                    # The pulse in progress completes (its balancing phase), nothing after it.
                    self.faults |= flag
                    if self.fault_electrode is None:
                        self.fault_electrode = e
                    if self.fault_time_s is None:
                        self.fault_time_s = (start + pw) / 1e6
                    self.armed = False
                    # Nothing after this pulse: also not from segments opened by writes that
                    # came while it was running (before its sense instant).
                    for later in self.segments[i:]:
                        later.end_us = min(later.end_us, start + 1)
                    break
            if seg.end_us != math.inf and seg.end_us + seg.pulse_us <= until_us and i == self._live:
                self._live += 1
            i += 1
        self._processed_us = until_us

    @staticmethod
    def _pulse_fault(seg: Segment, electrode: int, wave: PulseSense) -> R.FaultFlag:
        v_cmd = seg.v_pos[electrode]
        if abs(v_cmd) >= 299.0 or abs(seg.v_neg[electrode]) >= 299.0:
            return R.FaultFlag.OVERVOLTAGE
        limit = seg.clamp_a(electrode)
        if limit < 20e-6:
            return R.FaultFlag(0)
        v_s, i_s = abs(wave.sense_v), abs(wave.sense_a)
        if i_s >= 0.95 * limit and v_s < 0.9 * abs(v_cmd):
            if v_s / i_s < 1000.0:
                return R.FaultFlag.SHORT
            if not seg.electrode_limit_binds(electrode):
                return R.FaultFlag.OVERCURRENT
            # Held at the electrode's own limit: the board regulates, the host re-regulates.
            return R.FaultFlag(0)
        if v_s > 10.0 and i_s < 20e-6:
            return R.FaultFlag.OPEN
        return R.FaultFlag(0)

    # ----------------------------------------------------------------- what flowed
    def pulse_records(self, t0_s: float, t1_s: float) -> list[PulseRecord]:
        """Every pulse that overlaps [t0_s, t1_s), in time order (never beyond now)."""
        with self._lock:
            now = self._now_us()
            self._advance(now)
            lo = math.floor(t0_s * 1e6 + 1e-3)  # within a nanosecond of a tick is on it
            hi = min(math.ceil(t1_s * 1e6 - 1e-3), now)
            if lo < self.record_from_us and hi > lo:
                # never a trace with a hole in it: a safety check on it would pass wrongly
                raise ValueError(
                    f"the simulated board keeps what flowed from {self.record_from_us / 1e6:.3f} s"
                    f" on; the window asked begins at {t0_s:.3f} s (hold the record first)"
                )
            out: list[PulseRecord] = []
            for seg in self.segments:
                if seg.start_us >= hi or seg.end_us + seg.pulse_us <= lo:
                    continue
                for start, e in seg.pulses(lo - seg.pulse_us + 1, hi):
                    out.append(PulseRecord(start, e, self.wave_of(seg, start, e)))
            out.sort(key=lambda p: p.start_us)
            return out

    def now_s(self) -> float:
        return self.clock.now()


def _clip16(value: int) -> int:
    return max(-32768, min(32767, value))
