"""Pauses of the whole machine: a virtual machine's vCPUs stopped by its host.

    python -m benchmarks.vm_pauses [--minutes M] [--hogs N] [--period-ms P] [--per-cpu]

A probe that does nothing but sleep to a deadline every P ms (default 2) on ``SCHED_FIFO``
priority 40 (above the glove service's heartbeat, 20) in a process of its own: no other thread,
no interpreter lock to wait for, nothing to page in. When it wakes more than 3 ms late, the
machine did not run it: inside a VM that is the host descheduling the vCPUs (booked as steal
time in ``/proc/stat``). With ``--per-cpu`` one probe is pinned to each CPU: pauses at the same
instants on every CPU are the whole VM stopped, which no program inside it can work around.
``benchmarks.glove_service heartbeat`` runs one probe beside the demo and subtracts these pauses
from the board's gaps (what remains is the glove service's own lateness).
Prints one JSON document.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

PROBE_PRIORITY = 40
LATE_S = 0.003
HOG = "while True:\n    pass\n"


def steal_ms() -> dict[str, float]:
    """Stolen time per CPU (and ``cpu``, all of them) so far, in ms, from ``/proc/stat``."""
    tick_ms = 1000 / os.sysconf("SC_CLK_TCK")
    out: dict[str, float] = {}
    try:
        with open("/proc/stat") as f:
            for line in f:
                if line.startswith("cpu"):
                    fields = line.split()
                    out[fields[0]] = int(fields[8]) * tick_ms if len(fields) > 8 else 0.0
    except OSError:
        pass
    return out


def probe(seconds: float, period_s: float, priority: int, cpu: int | None) -> dict[str, Any]:
    """Sleep to a deadline every ``period_s`` for ``seconds``; each wake later than 3 ms is a
    pause ``[deadline, woke]`` (the pause began at most one period before the deadline)."""
    realtime = True
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (OSError, AttributeError):
        realtime = False
    if cpu is not None:
        os.sched_setaffinity(0, {cpu})
    lateness: list[float] = []
    pauses: list[list[float]] = []
    steal0 = steal_ms()
    start = time.monotonic()
    deadline = start + period_s
    end = start + seconds
    stopped: list[int] = []
    signal.signal(signal.SIGTERM, lambda *_: stopped.append(1))  # end early, record kept
    while deadline < end and not stopped:
        left = deadline - time.monotonic()
        if left > 0:
            time.sleep(left)
        woke = time.monotonic()
        late = woke - deadline
        lateness.append(late)
        if late > LATE_S:
            pauses.append([round(deadline, 6), round(woke, 6)])
        deadline += period_s
        if deadline < woke:  # no burst of wakes to catch up
            deadline = woke + period_s
    steal1 = steal_ms()
    lateness.sort()
    n = len(lateness)
    return {
        "cpu": cpu,
        "fifo": realtime,
        "period_ms": period_s * 1000,
        "wakes": n,
        "late_median_ms": round(lateness[n // 2] * 1000, 3) if n else None,
        "late_p999_ms": round(lateness[min(n - 1, int(0.999 * n))] * 1000, 3) if n else None,
        "late_max_ms": round(lateness[-1] * 1000, 3) if n else None,
        "pauses_over_3ms": len(pauses),
        "pauses_over_10ms": sum(b - a > 0.010 for a, b in pauses),
        "paused_ms": round(sum(b - a for a, b in pauses) * 1000, 1),
        "steal_ms": {k: round(v - steal0.get(k, 0.0), 1) for k, v in steal1.items()},
        "pauses": pauses,
    }


def rt_threads(min_priority: int = 1) -> dict[int, tuple[int, int, str, int]]:
    """Every real-time thread on the machine at ``min_priority`` or above:
    tid -> (pid, priority, the process's command line, CPU time so far in clock ticks)."""
    out: dict[int, tuple[int, int, str, int]] = {}
    for pid in (int(d) for d in os.listdir("/proc") if d.isdigit()):
        try:
            tids = os.listdir(f"/proc/{pid}/task")
        except OSError:
            continue
        command = ""
        for tid in tids:
            try:
                with open(f"/proc/{pid}/task/{tid}/stat") as f:
                    head, tail = f.read().rsplit(")", 1)
                fields = tail.split()
            except OSError:
                continue
            priority, policy = int(fields[37]), int(fields[38])  # rt_priority, policy
            if policy not in (1, 2) or priority < min_priority:
                continue
            if not command:
                try:
                    raw = Path(f"/proc/{pid}/cmdline").read_bytes()
                    command = raw.replace(b"\0", b" ").decode(errors="replace").strip()[:160]
                except OSError:
                    command = ""
                command = command or head.split("(", 1)[1]  # a kernel thread: its name
            out[int(tid)] = (pid, priority, command, int(fields[11]) + int(fields[12]))
    return out


def overlap_s(t0: float, t1: float, pauses: list[list[float]]) -> float:
    """How much of ``[t0, t1]`` the machine spent in ``pauses`` (sorted or not)."""
    return sum(max(0.0, min(t1, b) - max(t0, a)) for a, b in pauses)


def grid_phase(pauses: list[list[float]], grid_s: float = 0.1) -> dict[str, Any]:
    """Where on a ``grid_s`` grid the pauses ended: a host's CPU quota period shows as one phase."""
    if not pauses:
        return {"pauses": 0}
    phases = sorted(round((b % grid_s) * 1000, 1) for _a, b in pauses)
    best = max(
        phases,
        key=lambda p: sum(min(abs(q - p), grid_s * 1000 - abs(q - p)) <= 2.0 for q in phases),
    )
    near = sum(min(abs(q - best), grid_s * 1000 - abs(q - best)) <= 2.0 for q in phases)
    return {"pauses": len(phases), "phase_ms": best, "within_2ms_of_phase": near}


def coincidence(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """For pinned probes: the share of each CPU's pauses (over 10 ms) that another CPU's probe
    was paused through too."""
    out: dict[str, Any] = {}
    for r in runs:
        others = [p for o in runs if o is not r for p in o["pauses"]]
        long = [(a, b) for a, b in r["pauses"] if b - a > 0.010]
        shared = sum(overlap_s(a, b, others) > 0.5 * (b - a) for a, b in long)
        out[f"cpu{r['cpu']}"] = {"pauses_over_10ms": len(long), "also_paused_elsewhere": shared}
    return out


def _pinned_probe(args: argparse.Namespace, cpu: int) -> subprocess.Popen[str]:
    cmd = [sys.executable, "-m", "benchmarks.vm_pauses", "--raw", "--cpu", str(cpu)]
    cmd += ["--minutes", str(args.minutes), "--period-ms", str(args.period_ms)]
    cmd += ["--priority", str(args.priority)]
    root = Path(__file__).resolve().parents[1]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True, cwd=root)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = argparse.ArgumentParser(prog="python -m benchmarks.vm_pauses")
    p.add_argument("--minutes", type=float, default=1.0)
    p.add_argument("--hogs", type=int, default=0, help="Python busy loops alongside")
    p.add_argument("--period-ms", type=float, default=2.0)
    p.add_argument("--priority", type=int, default=PROBE_PRIORITY)
    p.add_argument("--per-cpu", action="store_true", help="one probe pinned to each CPU")
    p.add_argument("--cpu", type=int, help="pin the probe to this CPU")
    p.add_argument("--raw", action="store_true", help="one probe's whole record, every pause")
    p.add_argument("--out", help="with --raw: write the record here (else stdout)")
    args = p.parse_args(argv)
    seconds = args.minutes * 60
    if args.raw:
        doc = probe(seconds, args.period_ms / 1000, args.priority, args.cpu)
        if args.out:
            Path(args.out).write_text(json.dumps(doc))
        return doc
    started = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())
    load_before = Path("/proc/loadavg").read_text().strip()
    hogs = [subprocess.Popen([sys.executable, "-c", HOG]) for _ in range(args.hogs)]
    try:
        if args.per_cpu:
            children = [_pinned_probe(args, c) for c in sorted(os.sched_getaffinity(0))]
            runs = [json.loads(c.communicate()[0]) for c in children]
        else:
            runs = [probe(seconds, args.period_ms / 1000, args.priority, None)]
    finally:
        for h in hogs:
            h.kill()
    all_pauses = [q for r in runs for q in r["pauses"]]
    doc: dict[str, Any] = {
        "started": started,
        "minutes": args.minutes,
        "cpu_hogs": args.hogs,
        "probes": [{k: v for k, v in r.items() if k != "pauses"} for r in runs],
        "grid_100ms": grid_phase([q for q in all_pauses if q[1] - q[0] > 0.010]),
        "longest_pauses": sorted(all_pauses, key=lambda q: q[0] - q[1])[:20],
        "loadavg_before": load_before,
        "loadavg_end": Path("/proc/loadavg").read_text().strip(),
    }
    if args.per_cpu:
        doc["coincidence"] = coincidence(runs)
    return doc


if __name__ == "__main__":
    doc = main()
    if "--raw" in sys.argv and "--out" in sys.argv:
        pass
    elif "--raw" in sys.argv:
        print(json.dumps(doc))
    else:
        print(json.dumps(doc, indent=2))
