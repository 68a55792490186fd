"""The glove's self-test: identity, sensors, each electrode's impedance, and the fault path.

The fault path is tested on the board itself: heartbeats are withheld while pulsing and the
board must flag its watchdog and stop pulsing (its pulse counters freeze); an emergency stop must
freeze them too. With the simulator the electrode trace is checked as well.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from drivers.bus import I2CBus
from drivers.glove import registers as R
from drivers.glove.clock import Clock, RealClock
from drivers.glove.driver import GloveDriver
from drivers.glove.errors import GloveError
from drivers.glove.hv_identification import HvCalibration, identify_hv
from drivers.glove.link import BoardLink
from drivers.glove.safety import MIN_IMPEDANCE_OHM
from drivers.glove.settings import MAX_RAMP_MA_PER_S, StimulationSettings
from drivers.glove.simulator import GloveSimulator
from drivers.glove.trace import render_trace

MAX_SKIN_IMPEDANCE_OHM = 200_000.0
TEST_INTENSITY_MA = 1.0


def _check(checks: list[dict[str, Any]], name: str, ok: bool, detail: str, **extra: Any) -> bool:
    checks.append({"name": name, "ok": bool(ok), "detail": detail, **extra})
    return ok


def selftest(
    bus: I2CBus,
    sim: GloveSimulator | None,
    address: int = R.DEFAULT_ADDRESS,
    stored: Callable[[int], HvCalibration | None] | None = None,
    clock: Clock | None = None,
) -> dict[str, Any]:
    """Run every check; returns a JSON-ready report with ``ok`` and a list of ``checks``."""
    clock = clock or (sim.clock if sim is not None else RealClock())
    checks: list[dict[str, Any]] = []
    link = BoardLink(bus, address)
    report: dict[str, Any] = {"simulated": sim is not None, "checks": checks}
    try:
        _run(link, sim, clock, stored, checks, report)
    except GloveError as exc:
        _check(checks, "communication", False, str(exc))
    report["ok"] = bool(checks) and all(c["ok"] for c in checks)
    return report


def _run(
    link: BoardLink,
    sim: GloveSimulator | None,
    clock: Clock,
    stored: Callable[[int], HvCalibration | None] | None,
    checks: list[dict[str, Any]],
    report: dict[str, Any],
) -> None:
    ident = R.parse_identity(link.read(R.IDENTITY))
    ok = (
        ident.who_am_i == R.WHO_AM_I_VALUE
        and ident.fw_major == R.FIRMWARE_MAJOR
        and ident.electrodes in (6, 8)
    )
    _check(
        checks,
        "identity",
        ok,
        f"WHO_AM_I 0x{ident.who_am_i:02X}, firmware {ident.fw_major}.{ident.fw_minor}, "
        f"{ident.electrodes} electrodes, serial {ident.serial_text}",
    )
    report["glove"] = {
        "serial": ident.serial_text,
        "electrodes": ident.electrodes,
        "firmware": f"{ident.fw_major}.{ident.fw_minor}",
    }
    if not ok:
        return
    link.write(R.ARM, 0)
    link.write(R.DOT_MASK, 0)
    link.write(R.FAULT_CLEAR, R.FAULT_CLEAR_KEY)
    cal, _points = identify_hv(link, clock, serial=ident.serial)
    _check(
        checks,
        "HV converter sense",
        True,
        f"gain {cal.gain:.2f}, offset {cal.offset_v:+.2f} V, R² {cal.r_squared:.5f}, "
        f"worst residual {cal.worst_residual_v:.2f} V",
        gain=round(cal.gain, 4),
        offset_v=round(cal.offset_v, 4),
    )
    previous = stored(ident.serial) if stored else None
    if previous is not None:
        drift = abs(previous.gain - cal.gain) / cal.gain
        _check(
            checks,
            "stored HV calibration",
            drift < 0.02 and abs(previous.offset_v - cal.offset_v) < 2.0,
            f"stored gain {previous.gain:.2f} differs by {drift * 100:.2f}%",
        )
    # A 2 mA limit lets the impedance probe use 8 V; the current check then runs at 1 mA.
    settings = StimulationSettings(profile_intensity_ma=2 * TEST_INTENSITY_MA)
    driver = GloveDriver(
        link.bus, settings, address=link.address, calibration=cal, clock=clock, background=False
    )
    try:
        driver.open()
        _electrodes(driver, checks)
        if driver.fault is None:
            _current_sense(driver, link, checks)
        if driver.fault is None:
            _watchdog_path(driver, link, sim, clock, checks)
        _stop_path(driver, link, clock, checks)
    finally:
        driver.close()


def _electrodes(driver: GloveDriver, checks: list[dict[str, Any]]) -> None:
    if driver.fault is not None:
        _check(checks, "electrodes", False, f"fault while probing: {driver.fault}")
        return
    for e, z in enumerate(driver.measure_impedances()):
        if z is None:
            _check(checks, f"electrode {e}", False, "no pulse sensed (open?)", impedance_kohm=None)
            continue
        ok = MIN_IMPEDANCE_OHM < z < MAX_SKIN_IMPEDANCE_OHM
        state = "ok" if ok else ("shorted" if z <= MIN_IMPEDANCE_OHM else "open or dry")
        _check(
            checks,
            f"electrode {e}",
            ok,
            f"impedance {z / 1000:.1f} kΩ ({state})",
            impedance_kohm=round(z / 1000, 2),
        )


def _all_dots(driver: GloveDriver) -> int:
    return driver.electrode_map.cell_for_mask((1 << driver.electrode_map.electrode_count) - 1)


def _current_sense(driver: GloveDriver, link: BoardLink, checks: list[dict[str, Any]]) -> None:
    driver.set_intensity(TEST_INTENSITY_MA)
    driver.present_cell(_all_dots(driver))
    driver.wait(TEST_INTENSITY_MA / MAX_RAMP_MA_PER_S + 0.15)  # the ramp reaches it
    if driver.fault is not None:
        _check(checks, "current sense", False, f"fault while pulsing: {driver.fault}")
        return
    n = driver.electrode_map.electrode_count
    sensed_ma = [a / 1000.0 for a in link.read_values(R.SENSE_I)[:n]]
    worst = max(abs(abs(a) - TEST_INTENSITY_MA) for a in sensed_ma)
    _check(
        checks,
        "current sense",
        worst <= 0.15 * TEST_INTENSITY_MA,
        f"regulated to {TEST_INTENSITY_MA:.1f} mA; electrodes sensed "
        + ", ".join(f"{a:.2f}" for a in sensed_ma)
        + " mA",
    )


def _counts(link: BoardLink, n: int) -> list[int]:
    return link.read_values(R.PULSE_COUNT)[:n]


def _watchdog_path(
    driver: GloveDriver,
    link: BoardLink,
    sim: GloveSimulator | None,
    clock: Clock,
    checks: list[dict[str, Any]],
) -> None:
    n = driver.electrode_map.electrode_count
    withheld_at = clock.now()
    clock.sleep(0.15)  # no heartbeat for 150 ms: the board's 100 ms watchdog must expire
    board = R.parse_status(link.read(R.STATUS))
    before = _counts(link, n)
    clock.sleep(0.08)  # longer than a burst period: a running board would pulse meanwhile
    after = _counts(link, n)
    flagged = bool(board.faults & R.FaultFlag.WATCHDOG) and not board.status & R.Status.ARMED
    detail = f"watchdog flag {'set' if flagged else 'NOT set'}, pulses after {after != before}"
    extra: dict[str, Any] = {}
    if sim is not None and sim.fault_time_s is not None:
        period_s = 1.0 / driver.settings.pulse_rate_hz
        t_zero = sim.fault_time_s + period_s
        trace = render_trace(sim, t_zero, clock.now(), 200_000)
        residual = float(np.abs(trace.current_ma).max()) if trace.current_ma.size else 0.0
        extra["trace_max_ma_after_fault"] = residual
        extra["fault_after_heartbeat_s"] = round(sim.fault_time_s - withheld_at, 4)
        detail += f", trace after fault + 1 pulse period max {residual:.4f} mA"
        flagged = flagged and residual == 0.0
    _check(checks, "fault path: watchdog", flagged and after == before, detail, **extra)
    driver.service()  # the driver notices the board's fault and latches it
    driver.rearm()


def _stop_path(
    driver: GloveDriver, link: BoardLink, clock: Clock, checks: list[dict[str, Any]]
) -> None:
    n = driver.electrode_map.electrode_count
    if driver.fault is not None:
        _check(checks, "fault path: emergency stop", False, f"could not re-arm: {driver.fault}")
        return
    driver.present_cell(_all_dots(driver))
    driver.wait(0.1)
    moving = _counts(link, n)
    driver.emergency_stop("self-test")
    stopped = _counts(link, n)
    clock.sleep(0.08)
    later = _counts(link, n)
    armed = link.read_value(R.ARM)
    _check(
        checks,
        "fault path: emergency stop",
        later == stopped and not armed and any(moving),
        f"board armed {bool(armed)}, pulses after stop {later != stopped}",
    )
