"""The glove service's targets (issue 13), measured on the simulated board's own record.

    python -m benchmarks.glove_service heartbeat [--minutes M] [--hogs N]
    python -m benchmarks.glove_service latency [--cells N]
    python -m benchmarks.glove_service kills [--runs N]

* heartbeat: the whole headless demo reads (``fingereye demo --headless``, through the glove
  service it starts) for M minutes while N Python busy loops (default: one per core) load the
  machine; the board simulator inside the service records every gap between heartbeats while
  armed. Reports max, p99.9, p99, median and the watchdog's trips, as seen and less the
  machine's own pauses (a probe from ``benchmarks.vm_pauses`` runs beside it), the other
  real-time threads of the machine and, with ``FINGEREYE_GLOVE_DIAG=1`` in the environment,
  why each late heartbeat was late.
* latency: a client asks for a cell over the socket -> the first pulse of it on the board's
  schedule (the service's own simulator), N cells at 10 per second.
* kills: a client SIGKILLed mid-cell (the last current after the service saw the close, and the
  largest current after the kill against the one before) and the service SIGKILLed (the board,
  in a process of its own, is disarmed by its watchdog: time from the kill, last current after).
Prints one JSON document.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import textwrap
import threading
import time
from pathlib import Path
from typing import Any

from benchmarks.vm_pauses import overlap_s, rt_threads
from drivers.glove import realtime
from drivers.glove.client import ServiceAddress, connect_glove, observe_glove, socket_path_for
from drivers.glove.settings import StimulationSettings
from drivers.glove.sim_board import RemoteBus
from drivers.glove.simulator import LONG_GAP_US

ROOT = Path(__file__).resolve().parents[1]
HOG = "while True:\n    pass\n"
ALL_DOTS = 0b111111


def _quantile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * (len(ordered) - 1) + 0.5))]


def _loadavg() -> str:
    return Path("/proc/loadavg").read_text().strip()


def heartbeat(minutes: float, hogs: int) -> dict[str, Any]:
    home = Path(tempfile.mkdtemp(prefix="fe-hb-"))
    env = dict(os.environ, FINGEREYE_HOME=str(home), FINGEREYE_GLOVE_IDLE_EXIT_S="120")
    env.setdefault("OMP_THREAD_LIMIT", "1")
    load_before = _loadavg()
    # The machine's own pauses (a VM's host stopping its vCPUs), seen by a probe that only
    # sleeps, in a process of its own: the board's gaps less these are the service's own.
    pauses_path = home / "machine-pauses.json"
    pause_probe = subprocess.Popen(
        [sys.executable, "-m", "benchmarks.vm_pauses", "--raw", "--minutes", str(minutes + 0.5),
         "--out", str(pauses_path)],
        cwd=ROOT,
    )  # fmt: skip
    hog_procs = [subprocess.Popen([sys.executable, "-c", HOG]) for _ in range(hogs)]
    # Other real-time threads on the machine at or above the heartbeat's priority (other
    # glove services, boards and tests of the same shared machine): each second's CPU time.
    rt_samples: list[tuple[float, dict[int, tuple[int, int, str, int]]]] = []
    sampling = threading.Event()

    def sample_rt() -> None:
        while not sampling.wait(1.0):
            rt_samples.append((time.monotonic(), rt_threads(realtime.FIFO_PRIORITY)))

    sampler = threading.Thread(target=sample_rt, daemon=True)
    sampler.start()
    runs: list[dict[str, Any]] = []
    errors: list[str] = []
    end = time.monotonic() + minutes * 60
    try:
        time.sleep(2.0)
        # The demo reads its page (a minute or two at 30 wpm) again and again until the time is
        # up: every run is a client of the same service, whose board keeps every gap.
        while (left := end - time.monotonic()) > 1.0:
            demo = subprocess.run(
                [sys.executable, "-m", "app", "demo", "--headless", "--no-speech", "--json",
                 "--seconds", f"{left:.1f}", "--wpm", "30"],
                capture_output=True, text=True, env=env, cwd=ROOT, timeout=left + 300,
            )  # fmt: skip
            if demo.returncode != 0:  # e.g. the watchdog tripped: the board's record says why
                errors.append(f"{time.monotonic():.3f}: {demo.stderr.strip()[-200:]}")
                if len(errors) > 5:
                    break
                continue  # the reading starts again (a new demo, the same service and board)
            runs.append(json.loads(demo.stdout))
        load_during = _loadavg()
        ended_utc = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())
    finally:
        for p in hog_procs:
            p.kill()
    ended = time.monotonic()
    sampling.set()
    sampler.join(5)
    pause_probe.terminate()  # it stops (if still running) and writes its record
    pause_probe.wait(timeout=120)
    machine = (
        json.loads(pauses_path.read_text())
        if pauses_path.exists()
        else {"pauses": [], "steal_ms": None, "late_max_ms": None}
    )
    run_dir = home / "run"
    address = ServiceAddress(socket_path_for(run_dir, None), spawn=False)
    with observe_glove(address) as observer:
        # more gaps than one protocol line carries: the service writes them to files
        board = observer.request("board", path=str(home / "heartbeat-gaps.json"))
        status = observer.request("status", late_wakes_path=str(home / "late-wakes.json"))
    gaps_ms = [g / 1000 for g in json.loads(Path(board["heartbeat_gaps_path"]).read_text())]
    late_wakes = json.loads((home / "late-wakes.json").read_text())
    # each run's first gap after arming includes the open's impedance probe
    steady = gaps_ms[5:]
    ours = {status["pid"], pause_probe.pid}
    own = gaps_less_pauses(board.get("long_gaps", []), machine["pauses"], gaps_ms)
    return {
        "demo_errors": errors,
        "minutes": minutes,
        "cpu_hogs": hogs,
        "demo_runs": len(runs),
        "words_presented": sum(r["words_presented"] for r in runs),
        "heartbeats": len(gaps_ms),
        "max_gap_ms": round(max(gaps_ms), 3),
        "p999_gap_ms": round(_quantile(gaps_ms, 0.999), 3),
        "p99_gap_ms": round(_quantile(gaps_ms, 0.99), 3),
        "median_gap_ms": round(statistics.median(gaps_ms), 3),
        "max_gap_after_first_5_ms": round(max(steady), 3) if steady else None,
        "gaps_over_20_ms": sum(g > 20 for g in gaps_ms),
        "watchdog_trips": board["watchdog_trips"],
        "machine_pauses": {
            "over_3_ms": sum(a < ended for a, _b in machine["pauses"]),
            "over_10_ms": sum(b - a > 0.010 and a < ended for a, b in machine["pauses"]),
            "longest_ms": round(max((b - a for a, b in machine["pauses"]), default=0) * 1000, 2),
            "steal_ms": machine["steal_ms"],
            "probe_late_max_ms": machine["late_max_ms"],
        },
        **own,
        "late_wakes": late_wake_causes(late_wakes, machine["pauses"]),
        "other_realtime": other_realtime(rt_samples, ours),
        # the service's own account of the long gaps (the current client's driver only)
        "slow_beats_last_run": status.get("slow_beats", [])[-20:],
        "slow_gc": status.get("slow_gc", [])[-20:],
        "released_at_s": status.get("released_at_s", []),
        "realtime": status["realtime"],
        "loadavg_before": load_before,
        "loadavg_end": load_during,
        "ended": ended_utc,
        "targets": {"max_gap_ms": 20, "p999_gap_ms": 10, "watchdog_trips": 0},
    }


def gaps_less_pauses(
    long_gaps: list[list[float]], pauses: list[list[float]], gaps_ms: list[float]
) -> dict[str, Any]:
    """The board's gaps over 8 ms (end time, µs) less the time the machine was paused within
    each: what the glove service itself made the board wait. The probe's pause windows start
    at its deadline, up to one probe period after the pause began, so this over-counts the
    service's share, never under-counts it."""
    rows = []
    for end_s, gap_us in long_gaps:
        gap_s = gap_us / 1e6
        paused_s = overlap_s(end_s - gap_s, end_s, pauses)
        rows.append((end_s, gap_s * 1000, max(0.0, gap_s - paused_s) * 1000))
    short = [g for g in gaps_ms if g * 1000 <= LONG_GAP_US]
    complete = len(short) + len(rows) == len(gaps_ms)  # every long gap has its time
    adjusted = short + [own for _e, _g, own in rows] if complete else []
    return {
        "max_gap_less_machine_pauses_ms": round(max(adjusted), 3) if adjusted else None,
        "p999_gap_less_machine_pauses_ms": (
            round(_quantile(adjusted, 0.999), 3) if adjusted else None
        ),
        "gaps_over_20_ms_less_machine_pauses": sum(own > 20 for _e, _g, own in rows),
        "gaps_over_20_ms_in_a_machine_pause": sum(g > 20 >= own for _e, g, own in rows),
        "long_gaps": [
            {"end_s": round(e, 4), "gap_ms": round(g, 2), "less_pauses_ms": round(o, 2)}
            for e, g, o in sorted(rows, key=lambda r: -r[1])[:25]
        ],
    }


def late_wake_causes(wakes: list[dict[str, Any]], pauses: list[list[float]]) -> dict[str, Any]:
    """The heartbeat thread's wakes over 2 ms late (``FINGEREYE_GLOVE_DIAG=1``), by cause:
    the machine paused, the thread runnable behind another task, or woken and then waiting for
    the interpreter lock (it ran more than once)."""
    if not wakes:
        return {"recorded": 0}
    causes: dict[str, list[float]] = {
        "machine_paused": [], "runqueue": [], "interpreter_lock": [], "other": []
    }  # fmt: skip
    for w in wakes:
        if w.get("kind") == "beat":
            continue  # listed below
        t0, late_s = float(w["at_s"]), float(w["late_ms"]) / 1000
        if overlap_s(t0, t0 + late_s, pauses) > 0.5 * late_s:
            cause = "machine_paused"
        elif float(w["runqueue_wait_ms"]) > 0.5 * late_s * 1000:
            cause = "runqueue"
        elif int(w["times_run"]) > 1:
            cause = "interpreter_lock"
        else:
            cause = "other"
        causes[cause].append(float(w["late_ms"]))
    doc: dict[str, Any] = {"recorded": len(wakes)}
    for cause, late in causes.items():
        doc[cause] = {"wakes": len(late), "max_late_ms": max(late, default=0.0)}
    doc["over_10_ms_not_paused"] = [
        w for w in wakes
        if float(w["late_ms"]) > 10
        and overlap_s(float(w["at_s"]), float(w["at_s"]) + float(w["late_ms"]) / 1000, pauses)
        <= 0.5 * float(w["late_ms"]) / 1000
    ][:10]  # fmt: skip
    doc["slow_beats"] = [w for w in wakes if w.get("kind") == "beat"][-10:]
    return doc


def other_realtime(
    samples: list[tuple[float, dict[int, tuple[int, int, str, int]]]], ours: set[int]
) -> dict[str, Any]:
    """CPU time of the other processes' real-time threads at the heartbeat's priority or
    above, from one-second samples: in all, and the busiest seconds (which can hold the
    heartbeat runnable behind them, the 'runqueue' late wakes)."""
    tick_ms = 1000 / os.sysconf("SC_CLK_TCK")
    total: dict[str, float] = {}
    busiest: list[tuple[float, float, str]] = []
    for (_t0, before), (t1, after) in itertools.pairwise(samples):
        second: dict[str, float] = {}
        for tid, (pid, prio, command, ticks) in after.items():
            if pid in ours or tid not in before:
                continue
            used = (ticks - before[tid][3]) * tick_ms
            if used > 0:
                key = f"FIFO {prio}: {command}"
                second[key] = second.get(key, 0.0) + used
                total[key] = total.get(key, 0.0) + used
        if second:
            key, used = max(second.items(), key=lambda kv: kv[1])
            busiest.append((t1, used, key))
    busiest.sort(key=lambda b: -b[1])
    return {
        "samples": len(samples),
        "cpu_ms_by_process": dict(sorted(total.items(), key=lambda kv: -kv[1])[:10]),
        "busiest_seconds": [
            {"end_s": round(t, 2), "cpu_ms": round(u, 1), "who": k} for t, u, k in busiest[:10]
        ],
    }


def latency(cells: int) -> dict[str, Any]:
    run_dir = Path(tempfile.mkdtemp(prefix="fe-lat-"))
    address = ServiceAddress(socket_path_for(run_dir, None), idle_exit_s=5.0)
    glove = connect_glove(address, settings=StimulationSettings(profile_intensity_ma=2.0))
    latencies_ms: list[float] = []
    call_ms: list[float] = []
    cell_s = 0.1
    try:
        glove.set_intensity(2.0)
        time.sleep(0.6)  # past the soft start
        for k in range(cells):
            cell = 1 + k % 63
            t_request = time.monotonic()
            glove.present_cell(cell, cell_s)
            call_ms.append((time.monotonic() - t_request) * 1000)
            time.sleep(cell_s)
            starts = [
                t
                for t in glove.request("pulses", t0_s=t_request, t1_s=t_request + cell_s)
                if t >= t_request
            ]
            if starts:
                latencies_ms.append((min(starts) - t_request) * 1000)
    finally:
        glove.close()
    return {
        "cells": cells,
        "cells_with_a_pulse": len(latencies_ms),
        "median_ms": round(statistics.median(latencies_ms), 3),
        "p95_ms": round(_quantile(latencies_ms, 0.95), 3),
        "max_ms": round(max(latencies_ms), 3),
        "present_cell_round_trip_median_ms": round(statistics.median(call_ms), 3),
        "loadavg": _loadavg(),
        "target_median_ms": 5.0,
    }


def _client_kill(work: Path) -> dict[str, float]:
    address = ServiceAddress(socket_path_for(work / "run", None), idle_exit_s=5.0)
    child = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(f"""
            import time
            from pathlib import Path
            from drivers.glove.client import ServiceAddress, connect_glove
            from drivers.glove.settings import StimulationSettings
            a = ServiceAddress(Path({str(address.socket_path)!r}), idle_exit_s=5.0)
            g = connect_glove(a, settings=StimulationSettings(profile_intensity_ma=3.0),
                              intensity_ma=3.0)
            g.present_cell({ALL_DOTS})
            time.sleep(1.0)
            print("stimulating", flush=True)
            time.sleep(60)
        """)],
        stdout=subprocess.PIPE, text=True, cwd=ROOT,
    )  # fmt: skip
    try:
        assert child.stdout is not None and child.stdout.readline().strip() == "stimulating"
        t_kill = time.monotonic()
        child.send_signal(signal.SIGKILL)
        child.wait(10)
    finally:
        child.kill()
    with observe_glove(address) as observer:
        end = time.monotonic() + 10
        while observer.request("status")["busy"] and time.monotonic() < end:
            time.sleep(0.01)
        released = observer.request("status")["released_at_s"][-1]
        csv_path = work / "client.csv"
        t0 = t_kill - 0.5
        observer.trace(t0, released + 0.3, 100_000, path=csv_path, origin_s=t0)
    before, after = _split(csv_path, t0, t_kill)
    last = max((t for t, _i in after), default=released)
    return {
        "service_saw_close_after_kill_ms": (released - t_kill) * 1000,
        "last_current_after_close_ms": (last - released) * 1000,
        "max_ma_before_kill": max(before),
        "max_ma_after_kill": max((i for _t, i in after), default=0.0),
    }


def _service_kill(work: Path) -> dict[str, float]:
    board_path = work / "board.sock"
    board = subprocess.Popen(
        [sys.executable, "-m", "drivers.glove.sim_board", "--socket", str(board_path)],
        stdout=subprocess.PIPE, text=True, cwd=ROOT,
    )  # fmt: skip
    service = None
    try:
        assert board.stdout is not None and board.stdout.readline().strip() == "ready"
        sock = socket_path_for(work / "srun", None)
        service = subprocess.Popen(
            [sys.executable, "-m", "drivers.glove.service", "--socket", str(sock),
             "--sim-board", str(board_path)],
            cwd=ROOT, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        end = time.monotonic() + 20
        while not sock.exists() and time.monotonic() < end:
            time.sleep(0.02)
        glove = connect_glove(
            ServiceAddress(sock, spawn=False),
            settings=StimulationSettings(profile_intensity_ma=3.0),
            intensity_ma=3.0,
        )
        glove.present_cell(ALL_DOTS)
        time.sleep(1.0)
        t_kill = time.monotonic()
        service.send_signal(signal.SIGKILL)
        service.wait(10)
        time.sleep(0.4)
        bus = RemoteBus(board_path)
        seen = bus.call("board")
        t0 = t_kill - 0.5
        csv_path = work / "service.csv"
        bus.call("trace", t0, t_kill + 0.4, 100_000, str(csv_path), t0)
        bus.close()
        glove.close()
    finally:
        if service is not None:
            service.kill()
        board.kill()
    _before, after = _split(csv_path, t0, t_kill)
    last = max((t for t, _i in after), default=t_kill)
    return {
        "watchdog_after_kill_ms": (seen["fault_time_s"] - t_kill) * 1000,
        "last_current_after_kill_ms": (last - t_kill) * 1000,
        "last_current_after_watchdog_ms": (last - seen["fault_time_s"]) * 1000,
        "watchdog_trips": seen["watchdog_trips"],
    }


def _split(path: Path, t0: float, t_kill: float) -> tuple[list[float], list[tuple[float, float]]]:
    import csv

    before: list[float] = []
    after: list[tuple[float, float]] = []
    with path.open() as f:
        for r in csv.DictReader(f):
            t, i = t0 + float(r["t_s"]), abs(float(r["current_ma"]))
            if not i:
                continue
            if t < t_kill:
                before.append(i)
            else:
                after.append((t, i))
    return before, after


def kills(runs: int) -> dict[str, Any]:
    clients, services = [], []
    for _ in range(runs):
        clients.append(_client_kill(Path(tempfile.mkdtemp(prefix="fe-kc-"))))
        services.append(_service_kill(Path(tempfile.mkdtemp(prefix="fe-ks-"))))

    def worst(rows: list[dict[str, float]], key: str) -> float:
        return round(max(r[key] for r in rows), 3)

    return {
        "runs": runs,
        "client_kill": {
            "last_current_after_close_ms_max": worst(clients, "last_current_after_close_ms"),
            "service_saw_close_after_kill_ms_max": worst(
                clients, "service_saw_close_after_kill_ms"
            ),
            "stepped_up": any(r["max_ma_after_kill"] > r["max_ma_before_kill"] for r in clients),
            "target": "zero within one pulse period (2.857 ms at 350 Hz), never a step up",
        },
        "service_kill": {
            "watchdog_after_kill_ms_max": worst(services, "watchdog_after_kill_ms"),
            "last_current_after_kill_ms_max": worst(services, "last_current_after_kill_ms"),
            "last_current_after_watchdog_ms_max": worst(services, "last_current_after_watchdog_ms"),
            "target": "zero within 100 ms + one pulse period of the kill",
        },
        "client_runs": [{k: round(v, 3) for k, v in r.items()} for r in clients],
        "service_runs": [{k: round(v, 3) for k, v in r.items()} for r in services],
        "loadavg": _loadavg(),
    }


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = argparse.ArgumentParser(prog="python -m benchmarks.glove_service")
    sub = p.add_subparsers(dest="what", required=True)
    h = sub.add_parser("heartbeat")
    h.add_argument("--minutes", type=float, default=10.0)
    h.add_argument("--hogs", type=int, default=os.cpu_count() or 2)
    lat = sub.add_parser("latency")
    lat.add_argument("--cells", type=int, default=200)
    k = sub.add_parser("kills")
    k.add_argument("--runs", type=int, default=5)
    args = p.parse_args(argv)
    started = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())
    if args.what == "heartbeat":
        doc = heartbeat(args.minutes, args.hogs)
    elif args.what == "latency":
        doc = latency(args.cells)
    else:
        doc = kills(args.runs)
    doc["started"] = started
    return doc


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
