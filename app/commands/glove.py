"""`fingereye glove calibrate-hv|selftest|stimulate`: the electrotactile glove from the shell.

Without an I2C bus (or with --sim) the board simulator stands in for the glove, so every
command runs anywhere; the stimulate trace is the simulator's own electrode record.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import math
import os
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from app import paths
from app.errors import BadInput, ExitCode, HardwareError, UsageError
from app.output import emit_json, say, writable_target
from drivers.braille_out.glove import GloveBraille
from drivers.bus import I2CBus, available_buses, open_bus
from drivers.cells import dots_label, to_unicode
from drivers.glove import registers as R
from drivers.glove.board_lock import BoardInUse, BoardLock
from drivers.glove.client import (
    GloveBusy,
    GloveClient,
    ServiceAddress,
    ServiceUnavailable,
    UnknownUser,
    socket_path_for,
    start_service,
)
from drivers.glove.errors import CalibrationError, GloveNotFound, StimulationStopped
from drivers.glove.events import (
    CellPresented,
    EmergencyStop,
    FaultEvent,
    GloveEvent,
    IntensityChanged,
)
from drivers.glove.hv_identification import HvCalibration, identify_hv
from drivers.glove.link import BoardLink
from drivers.glove.physics import MIN_RATE_HZ
from drivers.glove.selftest import selftest
from drivers.glove.settings import OPAMP_LIMIT_MA, SettingsError, StimulationSettings
from drivers.glove.simulator import GloveSimulator

FAULTS = ("open", "short", "overcurrent", "i2c", "crc", "watchdog")
DEFAULT_CEILING_MA = 6.0
DEFAULT_INTENSITY_MA = 2.0
# A trace at 1 MHz is 10x the 100 kHz that resolves a pulse; 99999999999 Hz asked for 373 GiB.
MAX_TRACE_RATE_HZ = 1_000_000
MAX_TEXT_CHARS = 5000


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("glove", help="the electrotactile glove: calibrate, self-test, stimulate")
    inner: argparse._SubParsersAction[argparse.ArgumentParser] = p.add_subparsers(
        dest="glove_command", metavar="ACTION", parser_class=type(p)
    )

    cal = inner.add_parser("calibrate-hv", help="identify the HV converter (gain, offset, R²)")
    _bus_options(cal)
    cal.set_defaults(handler=run_calibrate)

    st = inner.add_parser("selftest", help="identity, sensors, impedances, fault path")
    _bus_options(st)
    st.set_defaults(handler=run_selftest)

    sm = inner.add_parser("stimulate", help="present text as braille on the glove")
    sm.add_argument("--text", required=True, help="text to present")
    sm.add_argument(
        "--intensity", type=float, metavar="MA",
        help=f"intensity, mA (default: the profile's, else {DEFAULT_INTENSITY_MA})",
    )  # fmt: skip
    sm.add_argument(
        "--ceiling", type=float, metavar="MA",
        help=f"clinician ceiling, mA (default: the profile's, else {DEFAULT_CEILING_MA})",
    )  # fmt: skip
    sm.add_argument(
        "--profile", metavar="NAME",
        help="use this stored profile's limits, intensity, timing and electrode gains",
    )  # fmt: skip
    sm.add_argument(
        "--gains", metavar="G,G,...",
        help="one gain 0-1 per electrode (6 or 8), scaling each electrode's current",
    )  # fmt: skip
    sm.add_argument("--grade", type=int, choices=[1, 2], default=2, help="braille grade")
    sm.add_argument("--wpm", type=float, default=30.0, help="reading speed, words per minute")
    sm.add_argument("--trace", metavar="FILE.csv", help="write the simulator's electrode trace")
    sm.add_argument(
        "--trace-rate", type=int, default=MIN_RATE_HZ, metavar="HZ",
        help=f"trace sample rate ({MIN_RATE_HZ}-{MAX_TRACE_RATE_HZ})",
    )  # fmt: skip
    sm.add_argument(
        "--inject", metavar="FAULT@SECONDS", help=f"simulate a fault: {'|'.join(FAULTS)}"
    )
    _bus_options(sm)
    sm.set_defaults(handler=run_stimulate)

    def no_action(_args: argparse.Namespace) -> int:
        p.print_help(sys.stderr)
        return ExitCode.USAGE

    p.set_defaults(handler=no_action)


def _bus_options(p: argparse.ArgumentParser) -> None:
    where = p.add_mutually_exclusive_group()
    where.add_argument("--sim", action="store_true", help="use the board simulator")
    where.add_argument("--bus", type=int, metavar="N", help="use I2C bus N (/dev/i2c-N)")
    p.add_argument(
        "--address", type=lambda s: int(s, 0), default=R.DEFAULT_ADDRESS,
        help=f"the board's I2C address (default 0x{R.DEFAULT_ADDRESS:02X})",
    )  # fmt: skip
    p.add_argument("--json", action="store_true", help="print one JSON document")


@contextlib.contextmanager
def _board(args: argparse.Namespace, holder: str) -> Iterator[tuple[I2CBus, GloveSimulator | None]]:
    """The bus to use: --bus N, --sim, else the first I2C bus, else the simulator.

    A real board is held for the whole command against the glove service (which alone drives
    it while a reader reads): refused while the service runs, and no service starts meanwhile.
    """
    if args.sim or (args.bus is None and not available_buses()):
        sim = GloveSimulator(address=args.address)
        try:
            yield sim, sim
        finally:
            sim.close()
        return
    number = args.bus if args.bus is not None else available_buses()[0]
    socket_path = glove_service_address(number).socket_path
    try:
        lock = BoardLock(socket_path, f"fingereye glove {holder}")
    except BoardInUse as exc:
        raise HardwareError(f"{exc}: stop reading (or the service) first") from None
    try:
        bus = open_bus(number)
        try:
            yield bus, None
        finally:
            bus.close()
    finally:
        lock.release()


def calibration_path(serial: int) -> Path:
    return paths.data_dir() / "glove" / f"FE-{serial:08X}.hv.json"


def stored_calibration(serial: int) -> HvCalibration | None:
    path = calibration_path(serial)
    if not path.exists():
        return None
    try:
        cal = HvCalibration.load(path)
    except CalibrationError:
        return None  # unreadable: identify again rather than stimulate on a bad line
    return cal if cal.serial == serial else None


def _identity(link: BoardLink) -> R.Identity:
    ident = R.parse_identity(link.read(R.IDENTITY))
    if ident.who_am_i != R.WHO_AM_I_VALUE:
        raise GloveNotFound(f"no Finger-Eye glove at 0x{link.address:02X}")
    return ident


def _identity_json(ident: R.Identity) -> dict[str, object]:
    return {
        "who_am_i": f"0x{ident.who_am_i:02X}",
        "firmware": f"{ident.fw_major}.{ident.fw_minor}",
        "electrodes": ident.electrodes,
        "serial": ident.serial_text,
    }


# --------------------------------------------------------------------------- calibrate-hv
def run_calibrate(args: argparse.Namespace) -> ExitCode:
    with _board(args, "calibrate-hv") as (bus, sim):
        link = BoardLink(bus, args.address)
        ident = _identity(link)
        link.write(R.ARM, 0)  # identification runs on the test load with electrodes off
        link.write(R.DOT_MASK, 0)
        cal, points = identify_hv(link, serial=ident.serial)
    path = calibration_path(ident.serial)
    cal.save(path)
    doc = {
        "glove": _identity_json(ident),
        "simulated": sim is not None,
        "gain": round(cal.gain, 4),
        "offset_v": round(cal.offset_v, 4),
        "r_squared": round(cal.r_squared, 7),
        "worst_residual_v": round(cal.worst_residual_v, 4),
        "zero_code": None if cal.zero_code is None else round(cal.zero_code, 2),
        "points": cal.points,
        "sweep": [{"dac_code": c, "sensed_v": round(v, 3)} for c, v in points],
        "saved": str(path),
    }
    if args.json:
        emit_json(doc)
    else:
        say(f"HV converter of glove {ident.serial_text}{' (simulated)' if sim else ''}:")
        say(f"  gain {cal.gain:.3f}, offset {cal.offset_v:+.3f} V")
        say(f"  R² {cal.r_squared:.6f}, worst residual {cal.worst_residual_v:.3f} V")
        say(f"  {cal.points} points; saved to {path}")
    return ExitCode.OK


# --------------------------------------------------------------------------- selftest
def run_selftest(args: argparse.Namespace) -> ExitCode:
    with _board(args, "selftest") as (bus, sim):
        doc = selftest(bus, sim, args.address, stored_calibration)
    if args.json:
        emit_json(doc)
    else:
        for check in doc["checks"]:
            mark = "ok  " if check["ok"] else "FAIL"
            say(f"{mark} {check['name']}: {check['detail']}")
        say("self-test passed" if doc["ok"] else "self-test FAILED")
    return ExitCode.OK if doc["ok"] else ExitCode.HARDWARE_FAULT


# --------------------------------------------------------------------------- stimulate
def _parse_inject(spec: str | None) -> tuple[str, float] | None:
    if spec is None:
        return None
    kind, sep, when = spec.partition("@")
    try:
        seconds = float(when)
    except ValueError:
        seconds = math.nan
    if not sep or kind not in FAULTS or not math.isfinite(seconds) or seconds < 0:
        raise UsageError(f"--inject wants FAULT@SECONDS with FAULT one of {', '.join(FAULTS)}")
    return kind, seconds


def profile_stimulation(name: str) -> tuple[StimulationSettings, float]:
    """A stored profile's glove settings and its intensity (``BadInput`` if it has none).

    The same mapping as the reading app's (limits, timing, electrode gains), so a profile
    stimulates the same way from every command.
    """
    from app.reading.presenter_backend import glove_settings
    from app.reading.store_profiles import StoreProfiles

    profiles = StoreProfiles(paths.database_path())
    try:
        reading = profiles.get(name).reading_settings()  # BadInput for an unknown name
    finally:
        profiles.close()
    try:
        stim = glove_settings(StimulationSettings(), reading)
    except SettingsError as exc:
        raise BadInput(f"profile {name}: {exc}") from None
    return stim, min(reading.intensity_ma, stim.max_current_ma)


def glove_service_address(bus_number: int | None) -> ServiceAddress:
    """Where this device's glove service listens, and what it opens when the app starts it."""
    idle = os.environ.get("FINGEREYE_GLOVE_IDLE_EXIT_S")
    return ServiceAddress(
        socket_path_for(paths.runtime_dir(), bus_number),
        db_path=paths.database_path(),
        calibration_dir=paths.data_dir() / "glove",
        log_path=paths.log_dir() / "glove-service.log",
        idle_exit_s=float(idle) if idle else 10.0,
    )


def start_glove_service(bus_number: int | None) -> None:
    """Start this device's glove service in the background (a front end's first step: it
    starts on the other core while the front end loads; ``open_glove`` then finds it)."""
    start_service(glove_service_address(bus_number), bus_number)


def open_glove(
    bus_number: int | None,
    profile: str | None = None,
    *,
    user: str | None = None,
    settings: StimulationSettings | None = None,
    intensity_ma: float | None = None,
) -> GloveBraille:
    """The glove as a braille output, through the glove service (started on demand): the
    simulator unless a bus, with a stored profile's limits, intensity and electrode gains when
    ``profile`` names one. The app's one way to the glove.

    The service holds every request to the limits of ``user`` (else ``profile``): that
    profile's clinician ceiling and comfort maximum (a user without a profile, or none: the
    device's default ceiling) and that user's prolonged-use limits.
    """
    if profile is not None:
        stim, profile_ma = profile_stimulation(profile)
        settings = settings or stim
        intensity_ma = profile_ma if intensity_ma is None else intensity_ma
    try:
        return GloveBraille.open(
            bus_number,
            settings,
            service=glove_service_address(bus_number),
            user=user or profile,
            intensity_ma=intensity_ma,
        )
    except (SettingsError, UnknownUser) as exc:  # e.g. eight gains for a six-electrode glove
        where = f"profile {profile}: " if profile else ""
        raise BadInput(f"{where}{exc}") from None
    except ServiceUnavailable as exc:
        raise HardwareError(str(exc)) from None
    except GloveBusy as exc:
        raise HardwareError(f"the glove is in use: {exc}") from None


def parse_gains(text: str) -> tuple[float, ...]:
    """Electrode gains from "1,0.5,1 1 1 0.8" (validated by StimulationSettings)."""
    parts = [p for p in text.replace(",", " ").split() if p]
    try:
        return tuple(float(p) for p in parts)
    except ValueError:
        raise BadInput(f"--gains wants numbers 0-1 separated by commas, not {text!r}") from None


def _stimulate_settings(args: argparse.Namespace) -> tuple[StimulationSettings, float]:
    """The settings and intensity asked for: the profile's, then the options on top.

    These are requests: the glove service clamps them to the profile's clinician ceiling and
    comfort maximum, or without a profile to the device's default ceiling (which only a
    clinician raises), so no option here can pass a ceiling.
    """
    if args.profile:
        settings, intensity = profile_stimulation(args.profile)
        if args.intensity is not None:
            intensity = min(args.intensity, settings.max_current_ma)
    else:
        intensity = DEFAULT_INTENSITY_MA if args.intensity is None else args.intensity
        settings = StimulationSettings(
            profile_intensity_ma=min(intensity, OPAMP_LIMIT_MA),
            clinician_ceiling_ma=OPAMP_LIMIT_MA,
        )
    changes: dict[str, Any] = {}
    if args.ceiling is not None:
        changes["clinician_ceiling_ma"] = min(args.ceiling, settings.clinician_ceiling_ma)
    if args.gains is not None:
        changes["electrode_gains"] = parse_gains(args.gains)
    try:
        settings = dataclasses.replace(settings, **changes)
    except SettingsError as exc:
        raise BadInput(str(exc)) from exc
    return settings, min(intensity, settings.max_current_ma)


def run_stimulate(args: argparse.Namespace) -> ExitCode:
    from app.braille import BrailleTranslator

    inject = _parse_inject(args.inject)
    if args.intensity is not None and (not math.isfinite(args.intensity) or args.intensity < 0):
        raise BadInput(f"intensity {args.intensity} mA must be a positive number")
    if args.ceiling is not None and (
        not math.isfinite(args.ceiling) or not 0 <= args.ceiling <= OPAMP_LIMIT_MA
    ):
        raise BadInput(f"clinician ceiling {args.ceiling} mA must be 0-{OPAMP_LIMIT_MA:.0f} mA")
    if not 1 <= args.wpm <= 300:
        raise BadInput(f"reading speed {args.wpm} wpm is outside 1-300")
    if not MIN_RATE_HZ <= args.trace_rate <= MAX_TRACE_RATE_HZ:
        raise BadInput(f"trace rate must be {MIN_RATE_HZ}-{MAX_TRACE_RATE_HZ} Hz")
    if len(args.text) > MAX_TEXT_CHARS:
        raise BadInput(f"--text is {len(args.text)} characters, more than {MAX_TEXT_CHARS}")
    if not args.text.strip():
        raise BadInput("nothing to present: --text is empty")
    if args.address != R.DEFAULT_ADDRESS:
        raise UsageError("the glove service drives the board at its default address only")
    translator = BrailleTranslator(args.grade)
    words = translator.translate_words(args.text)
    requested, intensity_ma = _stimulate_settings(args)
    bus_number = _bus_number(args)
    if args.trace:
        writable_target(args.trace)  # checked before any stimulation, not after it
    if bus_number is not None and (inject or args.trace):
        raise UsageError("--inject and --trace need the simulator (--sim)")
    events: list[GloveEvent] = []
    t_open = time.monotonic()
    shown: list[dict[str, Any]] = []
    if args.profile:
        glove = open_glove(bus_number, args.profile, settings=requested, intensity_ma=intensity_ma)
    else:
        glove = open_glove(bus_number, settings=requested, intensity_ma=intensity_ma)
    driver = glove.driver
    assert isinstance(driver, GloveClient)
    try:
        driver.add_listener(events.append)
        if args.trace and driver.simulated:
            driver.keep_record(t_open)  # the whole run's trace, however long it reads
        settings = driver.settings  # what the service allows this user
        intensity_ma = driver.target_ma
        t_start = driver.clock.now()
        if inject:
            driver.inject(inject[0], t_start + inject[1])
        _present_words(driver, words, args.wpm, shown, t_start)
        if driver.fault is None:
            driver.blank()
        t_end = driver.clock.now()
        driver.drain_events()
        doc = _stimulate_doc(
            args, settings, intensity_ma, driver, events, shown, t_start, t_end - t_start
        )
        if driver.simulated:
            doc["trace"] = _trace_doc(driver, args, t_open, t_end + 0.01, t_start)
    finally:
        glove.close()
    stopped = doc["stopped"]
    if args.json:
        emit_json(doc)
    else:
        for item in shown:
            say(f"{item['t_s']:7.3f} s  {item['unicode']}  {item['dots']}  ({item['word']})")
        used, limit = doc["intensity"]["used_ma"], doc["intensity"]["limit_ma"]
        asked = doc["intensity"]["requested_ma"]
        say(f"intensity used {used:.2f} mA (asked {asked:.2f}, limit {limit:.2f} mA)")
        gains = doc["settings"]["electrode_gains"]
        if gains is not None:
            say("electrode gains " + ", ".join(f"{g:g}" for g in gains))
        for fault in doc["faults"]:
            where = "" if fault["electrode"] is None else f" on electrode {fault['electrode']}"
            say(f"SAFETY STOP at {fault['t_s']:.3f} s: {fault['kind']}{where} ({fault['detail']})")
        if driver.simulated and args.trace:
            say(f"trace: {doc['trace']['rows']} rows in {args.trace}")
    return ExitCode.SAFETY_STOP if stopped else ExitCode.OK


def _bus_number(args: argparse.Namespace) -> int | None:
    """--bus N, --sim (None), else the first I2C bus, else the simulator (None)."""
    if args.sim:
        return None
    if args.bus is not None:
        return int(args.bus)
    buses = available_buses()
    return buses[0] if buses else None


def _present_words(
    driver: GloveClient, words: list[Any], wpm: float, shown: list[dict[str, Any]], t0: float
) -> None:
    word_s = 60.0 / wpm
    for word in words:
        if not word.cells:
            continue
        # A word's time is shared by its cells, within what a reader can feel.
        cell_s = min(2.0, max(0.15, word_s / len(word.cells)))
        for cell in word.cells:
            try:
                driver.present_cell(cell, cell_s)
            except StimulationStopped:
                return
            shown.append(
                {
                    "t_s": round(driver.clock.now() - t0, 4),
                    "cell": cell,
                    "unicode": to_unicode([cell]),
                    "dots": dots_label(cell),
                    "word": word.text,
                    "duration_s": round(cell_s, 3),
                }
            )
            if driver.wait(cell_s):
                return
        driver.blank()
        if driver.wait(cell_s):  # a pause the length of a cell between words
            return


def _stimulate_doc(
    args: argparse.Namespace,
    settings: StimulationSettings,
    intensity_ma: float,
    driver: GloveClient,
    events: list[GloveEvent],
    shown: list[dict[str, Any]],
    t0: float,
    duration_s: float,
) -> dict[str, Any]:
    levels = [e.intensity_ma for e in events if isinstance(e, CellPresented)]
    faults = [
        {
            "t_s": round(e.t_s - t0, 4),
            "kind": e.kind.value,
            "electrode": e.electrode,
            "detail": e.detail,
        }
        for e in events
        if isinstance(e, FaultEvent)
    ]
    stops = [
        {"t_s": round(e.t_s - t0, 4), "source": e.source}
        for e in events
        if isinstance(e, EmergencyStop)
    ]
    changes = [e for e in events if isinstance(e, IntensityChanged)]
    return {
        "text": args.text,
        "grade": args.grade,
        "simulated": driver.simulated,
        "glove": _identity_json(driver.identity) if driver.identity else None,
        "cells": shown,
        "profile": args.profile,
        "intensity": {
            "requested_ma": args.intensity if args.intensity is not None else intensity_ma,
            "ceiling_ma": settings.clinician_ceiling_ma,
            "limit_ma": round(settings.max_current_ma, 4),
            "used_ma": round(intensity_ma, 4),
            "user": driver.user,
            "max_ramped_ma": round(max(levels), 4) if levels else 0.0,
            "changes": len(changes),
        },
        "settings": {
            "phase_width_us": settings.phase_width_us,
            "pulse_rate_hz": settings.pulse_rate_hz,
            "burst_pulses": settings.burst_pulses,
            "burst_rate_hz": settings.burst_rate_hz,
            "electrode_gains": None if driver.identity is None else list(driver.electrode_gains),
        },
        "faults": faults,
        "emergency_stops": stops,
        "stopped": driver.fault is not None or bool(faults) or bool(stops),
        "duration_s": round(duration_s, 3),
    }


def _trace_doc(
    driver: GloveClient, args: argparse.Namespace, t0_s: float, t1_s: float, origin_s: float
) -> dict[str, Any]:
    """Limits seen on the simulator's trace (the service renders it), and the CSV (t_s from the
    start of stimulation)."""
    doc: dict[str, Any] = {"rate_hz": args.trace_rate, "t0_s": round(t0_s - origin_s, 4)}
    path = Path(args.trace) if args.trace else None
    if path is not None:
        try:
            path.parent.resolve(strict=True)
            path.touch()
        except OSError as exc:
            raise BadInput(f"cannot write {args.trace}: {exc.strerror or exc}") from exc
    try:
        seen = driver.trace(t0_s, t1_s, args.trace_rate, path=path, origin_s=origin_s)
    except StimulationStopped as exc:
        raise HardwareError(f"no trace from the glove service: {exc}") from None
    doc["max_abs_current_ma"] = round(seen["max_abs_current_ma"], 4)
    doc["max_abs_current_ma_by_electrode"] = [
        round(ma, 4) for ma in seen["max_abs_current_ma_by_electrode"]
    ]
    doc["max_abs_voltage_v"] = round(seen["max_abs_voltage_v"], 3)
    if path is not None:
        doc["rows"] = seen["rows"]
        doc["path"] = args.trace
    return doc
