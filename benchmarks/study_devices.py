"""Twenty devices syncing at once to one server, and a device whose network is down.

Targets: 20 devices at once, no errors, all rows present; network down (server stopped, a
host that refuses): reading unaffected, the sync exits with one line and exit code 7, and the
next sync once the server is back sends everything.

Each device is a real `fingereye sessions sync` process with its own database (3 h of samples).
"Reading unaffected" is measured on the real session log: a session recording 10 samples a
second while syncs fail, its flush latency and every record saved.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from app.sessions import events as ev
from app.sessions.writer import SessionLog
from benchmarks._study import build_device, dsn_file, make_study, stamp
from tests.pg_server import find_bin_dir, throwaway_server

DEVICES = int(os.environ.get("STUDY_DEVICES", "20"))
HOURS = 3.0
PIN = "739146"


def _cli(home: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "FINGEREYE_HOME": str(home)}
    return subprocess.run([sys.executable, "-m", "app", "sessions", *args], input=PIN + "\n",
                          text=True, env=env, capture_output=True, timeout=900)  # fmt: skip


def _device(root: Path, n: int) -> tuple[Path, int]:
    home = root / f"dev{n:02d}"
    (home / "data").mkdir(parents=True)
    samples = build_device(home / "data" / "fingereye.sqlite3", HOURS)
    assert _cli(home, "pin", "--pin-stdin").returncode == 0
    return home, samples


def many_devices(root: Path, server_sql: object, study_dsn: str) -> dict[str, object]:
    homes = [_device(root, n) for n in range(DEVICES)]
    f = dsn_file(root / "device.dsn", study_dsn)
    t0 = time.perf_counter()
    with ThreadPoolExecutor(DEVICES) as pool:
        runs = list(
            pool.map(
                lambda h: (
                    _cli(h[0], "sync", "--to-file", str(f), "--pin-stdin", "--json"),
                    time.perf_counter() - t0,
                ),
                homes,
            )
        )
    wall = time.perf_counter() - t0
    errors = [r.stderr.strip() for r, _ in runs if r.returncode != 0]
    expected = sum(s for _, s in homes)
    return {
        "devices": DEVICES,
        "samples_each": homes[0][1],
        "wall_s": round(wall, 1),
        "slowest_device_s": round(max(t for _, t in runs), 1),
        "errors": errors,
        "samples_expected": expected,
        "samples_on_server": server_sql("SELECT count(*) FROM electrode_samples")[0][0],  # type: ignore[operator]
        "devices_on_server": server_sql("SELECT count(DISTINCT device_uid) FROM sessions")[0][0],  # type: ignore[operator]
    }


def network_down(root: Path, server: object, study_dsn: str) -> dict[str, object]:
    home, samples = _device(root, 99)
    db = home / "data" / "fingereye.sqlite3"
    bad = dsn_file(root / "bad.dsn", "host=127.0.0.1 port=1 dbname=study user=glove")
    good = dsn_file(root / "good.dsn", study_dsn)
    log = SessionLog(db)
    s = log.start(ev.SessionStart("ana", "glove-1", {}, "braille"))
    flushes: list[float] = []
    recorded = 0
    stop = threading.Event()

    def reading() -> None:
        nonlocal recorded
        while not stop.is_set():
            for e in range(10):
                if s.record(ev.ElectrodeSummary(e % 6 + 1, 1.0, 1.5, 70.0, 40.0)):
                    recorded += 1
            t = time.perf_counter()
            log.flush(5)
            flushes.append(time.perf_counter() - t)
            time.sleep(max(0.0, 1.0 - (time.perf_counter() - t)))

    reader = threading.Thread(target=reading)
    reader.start()
    t0 = time.perf_counter()
    refused = _cli(home, "sync", "--to-file", str(bad), "--pin-stdin")
    refused_s = time.perf_counter() - t0
    server.stop()  # type: ignore[attr-defined]
    t0 = time.perf_counter()
    stopped = _cli(home, "sync", "--to-file", str(good), "--pin-stdin")
    stopped_s = time.perf_counter() - t0
    server.restart_stopped()  # type: ignore[attr-defined]
    stop.set()
    reader.join()
    s.end("ended")
    log.close()
    back = _cli(home, "sync", "--to-file", str(good), "--pin-stdin", "--json")
    sent = json.loads(back.stdout)["sent"] if back.returncode == 0 else {}
    return {
        "refused_host": {"exit_code": refused.returncode, "stderr": refused.stderr.strip(),
                         "seconds": round(refused_s, 2)},
        "server_stopped": {"exit_code": stopped.returncode, "stderr": stopped.stderr.strip(),
                           "seconds": round(stopped_s, 2)},
        "reading_during_failures": {
            "records": recorded,
            "flushes": len(flushes),
            "max_flush_s": round(max(flushes), 3) if flushes else None,
            "log_failing": log.failing,
        },
        "server_back": {"exit_code": back.returncode,
                        "samples_sent": sent.get("electrode_samples"),
                        "samples_expected": samples + recorded},
    }  # fmt: skip


def main() -> dict[str, object]:
    if find_bin_dir() is None:
        return {"skipped": "PostgreSQL (Debian package postgresql) is not installed"}
    out: dict[str, object] = {"start": stamp()}
    with tempfile.TemporaryDirectory() as tmp, throwaway_server(fsync=True) as server:
        root = Path(tmp)
        study = make_study(server, "devices")
        out["many_devices"] = many_devices(root, lambda q: server.sql(q, "devices"), study.device)
        out["mid"] = stamp()
        other = make_study(server, "offline")
        out["network_down"] = network_down(root, server, other.device)
    out["end"] = stamp()
    md = out["many_devices"]
    nd = out["network_down"]
    assert isinstance(md, dict) and isinstance(nd, dict)
    out["meets_targets"] = (
        not md["errors"]
        and md["samples_on_server"] == md["samples_expected"]
        and nd["refused_host"]["exit_code"] == 7
        and nd["server_stopped"]["exit_code"] == 7
        and nd["server_back"]["samples_sent"] == nd["server_back"]["samples_expected"]
        and nd["reading_during_failures"]["log_failing"] is None
    )
    return out


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
