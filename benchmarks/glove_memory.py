"""The glove service's memory while the demo reads (issue 12's memory target).

Starts ``fingereye demo --headless`` as a user would (it starts the glove service on the board
simulator), samples the service's resident memory (RSS), its proportional share (PSS) and its
locked memory every few seconds, and reports them with the growth per minute after the first
half-minute (a least-squares slope: the service's record of the board must not grow while a
reader reads).

usage: python -m benchmarks.glove_memory [SECONDS] [SAMPLE_EVERY_S]
"""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]


def _memory_mb(pid: int) -> dict[str, float]:
    """RSS, PSS and locked memory of one process, in MB (from /proc); {} once it has gone."""
    out: dict[str, float] = {}
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        key, _, value = line.partition(":")
        if key in ("VmRSS", "VmLck"):
            out[key[2:].lower()] = round(int(value.split()[0]) / 1024, 2)
    for line in Path(f"/proc/{pid}/smaps_rollup").read_text().splitlines():
        if line.startswith("Pss:"):
            out["pss"] = round(int(line.split()[1]) / 1024, 2)
    return out if "rss" in out and "pss" in out else {}


def _service_pid(home: str) -> int | None:
    """The glove service of this FINGEREYE_HOME (it outlives the demo run that started it)."""
    import psutil

    for p in psutil.process_iter(["cmdline"]):
        cmd = " ".join(p.info["cmdline"] or ())
        if "drivers.glove.service" in cmd and home in cmd:
            return int(p.pid)
    return None


def _slope_per_min(points: list[tuple[float, float]]) -> float | None:
    if len(points) < 3:
        return None
    n = len(points)
    mt = sum(t for t, _ in points) / n
    mv = sum(v for _, v in points) / n
    den = sum((t - mt) ** 2 for t, _ in points)
    return None if den == 0 else 60 * sum((t - mt) * (v - mv) for t, v in points) / den


def main(read_s: float = 300.0, every_s: float = 5.0) -> dict[str, Any]:
    home = tempfile.mkdtemp(prefix="fe-glove-mem-")
    # One service for every run: the demo reads its 60-word page in about 70 s, so it is read
    # again until ``read_s`` is up, by the same service (as a reader reading page after page).
    env = {**os.environ, "FINGEREYE_HOME": home, "FINGEREYE_GLOVE_IDLE_EXIT_S": "60"}
    env.setdefault("OMP_THREAD_LIMIT", "1")
    cmd = [sys.executable, "-m", "app", "demo", "--headless", "--no-speech", "--json"]
    t0 = time.monotonic()
    samples: list[dict[str, float]] = []
    runs: list[dict[str, Any]] = []
    run_ends: list[float] = []
    pid = None
    while (left := read_s - (time.monotonic() - t0)) > 5:
        demo = subprocess.Popen(
            [*cmd, "--seconds", f"{left:.0f}"],
            cwd=str(ROOT),
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        try:
            while demo.poll() is None:
                pid = pid or _service_pid(home)
                if pid is not None:
                    with contextlib.suppress(OSError):
                        if mem := _memory_mb(pid):
                            samples.append({"t_s": round(time.monotonic() - t0, 1), **mem})
                time.sleep(every_s if pid else 0.1)
            out, err = demo.communicate(timeout=30)
        finally:
            if demo.poll() is None:
                demo.kill()
        run: dict[str, Any] = {"exit_code": demo.returncode}
        with contextlib.suppress(ValueError):
            doc = json.loads(out)
            run.update({k: doc[k] for k in ("words_presented", "limit_reached") if k in doc})
        if demo.returncode:
            run["stderr_tail"] = err.strip().splitlines()[-2:]
        runs.append(run)
        run_ends.append(round(time.monotonic() - t0, 1))
        # a run that stops early (a watchdog trip on an overloaded machine: exit 6) is noted
        # and the page read again; three failures in a row end the measurement
        if len(runs) >= 3 and all(r["exit_code"] for r in runs[-3:]):
            break
    services = {pid, _service_pid(home)} - {None}
    late = [(s["t_s"], s["rss"]) for s in samples if s["t_s"] >= 30]
    late_pss = [(s["t_s"], s["pss"]) for s in samples if s["t_s"] >= 30]
    slope, slope_pss = _slope_per_min(late), _slope_per_min(late_pss)
    return {
        "read_s": read_s,
        "runs": runs,
        "service_processes": len(services),
        "service_samples": len(samples),
        "first": samples[0] if samples else None,
        "at_30s": next((s for s in samples if s["t_s"] >= 30), None),
        "last": samples[-1] if samples else None,
        # (t_s, RSS MB, PSS MB) about every 30 s: where it grows (a new client, or reading)
        "every_30s": [
            (s["t_s"], s["rss"], s["pss"])
            for i, s in enumerate(samples)
            if i == 0 or int(s["t_s"] // 30) != int(samples[i - 1]["t_s"] // 30)
        ],
        "run_ends_s": run_ends,
        "peak_rss_mb": round(max((s["rss"] for s in samples), default=0.0), 1),
        "peak_pss_mb": round(max((s["pss"] for s in samples), default=0.0), 1),
        "rss_growth_mb_per_min_after_30s": None if slope is None else round(slope, 3),
        "pss_growth_mb_per_min_after_30s": None if slope_pss is None else round(slope_pss, 3),
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "load_average": [round(x, 2) for x in os.getloadavg()],
    }


if __name__ == "__main__":
    argv = sys.argv[1:]
    print(
        json.dumps(
            main(float(argv[0]) if argv else 300.0, float(argv[1]) if len(argv) > 1 else 5.0),
            indent=2,
        )
    )
