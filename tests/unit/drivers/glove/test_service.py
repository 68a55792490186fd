"""The glove service as its own process: what a client's death and the service's death leave on
the simulated board's own trace; the socket's permissions; the protocol's version; the clamp."""

from __future__ import annotations

import csv
import json
import os
import signal
import socket
import stat
import subprocess
import sys
import textwrap
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from drivers.glove import protocol as P
from drivers.glove.client import (
    ServiceAddress,
    connect_glove,
    observe_glove,
    socket_path_for,
)
from drivers.glove.errors import StimulationStopped
from drivers.glove.events import FaultEvent
from drivers.glove.settings import StimulationSettings
from drivers.glove.sim_board import RemoteBus

ROOT = Path(__file__).resolve().parents[4]
PULSE_PERIOD_S = 1 / 350  # the default pulse rate
ALL_DOTS = 0b111111


def wait_until(predicate, timeout_s: float = 20.0) -> None:  # type: ignore[no-untyped-def]
    end = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < end, "condition not reached in time"
        time.sleep(0.02)


def trace_rows(path: Path, origin_s: float) -> list[tuple[float, int, float]]:
    """(t on the monotonic clock, electrode, current mA) from the board's own CSV."""
    with path.open() as f:
        return [
            (origin_s + float(r["t_s"]), int(r["electrode"]), float(r["current_ma"]))
            for r in csv.DictReader(f)
        ]


@pytest.fixture
def address(tmp_path: Path) -> Iterator[ServiceAddress]:
    addr = ServiceAddress(
        socket_path_for(tmp_path / "run", None),
        log_path=tmp_path / "service.log",
        idle_exit_s=3.0,
    )
    yield addr
    addr.socket_path.unlink(missing_ok=True)  # the idle service sees it gone and exits


def test_a_killed_client_leaves_the_glove_at_zero_within_one_pulse(
    address: ServiceAddress, tmp_path: Path
) -> None:
    child = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(f"""
            import time
            from pathlib import Path
            from drivers.glove.client import ServiceAddress, connect_glove
            from drivers.glove.settings import StimulationSettings
            addr = ServiceAddress(Path({str(address.socket_path)!r}),
                                  log_path=Path({str(address.log_path)!r}), idle_exit_s=3.0)
            g = connect_glove(addr, settings=StimulationSettings(profile_intensity_ma=3.0),
                              intensity_ma=3.0)
            g.present_cell({ALL_DOTS})
            time.sleep(1.0)  # ramped up to 3 mA
            print("stimulating", flush=True)
            time.sleep(60)
        """)],
        stdout=subprocess.PIPE, text=True, cwd=ROOT,
    )  # fmt: skip
    try:
        assert child.stdout is not None
        assert child.stdout.readline().strip() == "stimulating"
        t_kill = time.monotonic()
        child.send_signal(signal.SIGKILL)  # mid-cell
        child.wait(10)
    finally:
        child.kill()
    with observe_glove(address) as observer:
        wait_until(lambda: not observer.request("status")["busy"])
        released_s = observer.request("status")["released_at_s"][-1]
        csv_path = tmp_path / "trace.csv"
        t0 = t_kill - 0.5
        observer.trace(t0, released_s + 0.3, 100_000, path=csv_path, origin_s=t0)
    rows = trace_rows(csv_path, t0)
    before = [abs(i) for t, _e, i in rows if t < t_kill and i]
    after = [(t, abs(i)) for t, _e, i in rows if t >= t_kill and i]
    assert before and 2.9 <= max(before) <= 3.0 + 1e-6  # it was stimulating at 3 mA
    # Zero within one pulse period of the service seeing the socket close ...
    assert all(t <= released_s + PULSE_PERIOD_S for t, _i in after), (released_s, after[-1:])
    # ... and on the way never a step up.
    assert all(i <= max(before) + 1e-6 for _t, i in after)


def test_a_killed_service_is_zeroed_by_the_boards_watchdog(tmp_path: Path) -> None:
    board_path = tmp_path / "board.sock"
    board = subprocess.Popen(
        [sys.executable, "-m", "drivers.glove.sim_board", "--socket", str(board_path)],
        stdout=subprocess.PIPE, text=True, cwd=ROOT,
    )  # fmt: skip
    service: subprocess.Popen[bytes] | None = None
    try:
        assert board.stdout is not None and board.stdout.readline().strip() == "ready"
        sock_path = socket_path_for(tmp_path / "run", None)
        service = subprocess.Popen(
            [sys.executable, "-m", "drivers.glove.service", "--socket", str(sock_path),
             "--sim-board", str(board_path), "--log", str(tmp_path / "service.log")],
            cwd=ROOT,
        )  # fmt: skip
        wait_until(sock_path.exists)
        addr = ServiceAddress(sock_path, spawn=False)
        glove = connect_glove(addr, settings=StimulationSettings(profile_intensity_ma=3.0))
        glove.set_intensity(3.0)
        glove.present_cell(ALL_DOTS)
        time.sleep(1.0)
        t_kill = time.monotonic()
        service.send_signal(signal.SIGKILL)
        service.wait(10)
        time.sleep(0.4)
        bus = RemoteBus(board_path)
        seen = bus.call("board")
        t0 = t_kill - 0.5
        csv_path = tmp_path / "trace.csv"
        bus.call("trace", t0, t_kill + 0.4, 100_000, str(csv_path), t0)
        bus.close()
        # The client hears of it, and stimulation is refused from then on.
        wait_until(lambda: isinstance(glove.fault, FaultEvent))
        with pytest.raises(StimulationStopped):
            glove.present_cell(ALL_DOTS)
        glove.close()
    finally:
        if service is not None:
            service.kill()
        board.kill()
    assert seen["watchdog_trips"] == 1 and not seen["armed"]
    fault_s = seen["fault_time_s"]
    assert fault_s <= t_kill + 0.100 + 0.005  # 100 ms after the last heartbeat before the kill
    rows = trace_rows(csv_path, t0)
    assert max(abs(i) for t, _e, i in rows if t < t_kill) >= 2.9
    after = [t for t, _e, i in rows if t >= t_kill and i]
    assert after, "it was stimulating until the watchdog"
    assert max(after) <= fault_s + PULSE_PERIOD_S


def test_the_socket_is_private_and_speaks_one_version(address: ServiceAddress) -> None:
    glove = connect_glove(address)
    try:
        mode = stat.S_IMODE(os.stat(address.socket_path).st_mode)
        assert mode == 0o600
        raw = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        raw.connect(str(address.socket_path))
        raw.sendall(P.encode({"id": 1, "op": "hello", "args": {"version": 99}}))
        reply = P.LineReader(raw).read()
        assert reply is not None and reply["error"]["type"] == "VersionMismatch"
        assert P.LineReader(raw).read() is None  # and it hangs up
        raw.close()
    finally:
        glove.close()


def test_the_service_clamps_what_a_client_asks_to_the_device_ceiling(
    address: ServiceAddress,
) -> None:
    # No profile store: the device's default ceiling (4 mA) holds whatever the client sends.
    asked = StimulationSettings(profile_intensity_ma=10.0, clinician_ceiling_ma=10.0)
    glove = connect_glove(address, settings=asked, intensity_ma=10.0)
    try:
        assert glove.limit_ma == 4.0 and glove.target_ma == 4.0
        glove.update_settings(asked)
        assert glove.settings.clinician_ceiling_ma == 4.0
        assert glove.set_intensity(9.0) == 4.0
        t0 = time.monotonic()
        glove.present_cell(ALL_DOTS)
        glove.wait(1.3)  # the ramp reaches 4 mA in 1 s
        glove.blank()
        seen = glove.trace(t0, time.monotonic(), 100_000)
        assert 3.9 <= seen["max_abs_current_ma"] <= 4.0 + 1e-6
    finally:
        glove.close()


def test_every_event_crosses_the_socket_unchanged() -> None:
    from drivers.glove import events as ge

    events = [
        ge.CellPresented(1.0, 3, 3, 0.5, 2.0),
        ge.IntensityChanged(1.0, 9.0, 4.0, 4.0, "request"),
        ge.FaultEvent(1.0, ge.FaultKind.SHORT, 2, "sensed 150 ohm"),
        ge.EmergencyStop(1.0, "voice"),
        ge.Rearmed(1.0),
        ge.TelemetrySecond(1.0, (ge.ElectrodeSecond(0, 30, 2.0, 2.1, 40.0, 41.0, 20.0),)),
        ge.UsageWarning(1.0, "lim", "session", 60.0),
        ge.UsageLimitReached(1.0, "lim", "daily"),
    ]
    for event in events:
        line = P.encode({"event": P.event_to_json(event)})
        again = P.event_from_json(json.loads(line)["event"])
        assert again == event
    settings = StimulationSettings(electrode_gains=(1, 0.5, 0, 1, 1, 1))
    assert P.settings_from_json(P.settings_to_json(settings)) == settings
