"""Sync throughput to a local study server (targets: >= 50,000 samples/s; a device-month,
30 h at 10 samples/s = 1.08 M samples, in <= 60 s).

A real PostgreSQL (Debian's package, fsync on) in a temporary folder on a Unix socket; the
device's database holds a month of one participant's reading. Timed: ``sync()`` from the call
to the last acknowledgement (every stream: sessions, samples, words, events...), then the
same through ``fingereye sessions sync`` as a process (start-up, PIN check, sync, audit).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from app.sessions.schema import open_database
from app.study.sync import sync
from benchmarks._study import build_device, dsn_file, make_study, stamp
from tests.pg_server import find_bin_dir, throwaway_server

HOURS = 30.0
PIN = "739146"


def main() -> dict[str, object]:
    if find_bin_dir() is None:
        return {"skipped": "PostgreSQL (Debian package postgresql) is not installed"}
    out: dict[str, object] = {"start": stamp()}
    with tempfile.TemporaryDirectory() as tmp, throwaway_server(fsync=True) as server:
        db = Path(tmp) / "data" / "fingereye.sqlite3"
        db.parent.mkdir()
        t0 = time.perf_counter()
        samples = build_device(db, HOURS)
        out["samples"] = samples
        out["build_s"] = round(time.perf_counter() - t0, 1)
        study = make_study(server, "bench")
        conn = open_database(db)
        t0, cpu0 = time.perf_counter(), time.process_time()
        result = sync(conn, study.device)
        elapsed = time.perf_counter() - t0
        conn.close()
        count = server.sql("SELECT count(*) FROM electrode_samples", "bench")[0][0]
        out["device_month"] = {
            "rows_sent": result.rows_sent,
            "samples_on_server": count,
            "seconds": round(elapsed, 2),
            "sync_cpu_s": round(time.process_time() - cpu0, 2),
            "samples_per_s": round(samples / elapsed),
            "rows_per_s": round(result.rows_sent / elapsed),
            "batches": result.batches,
        }
        # The same month again through the CLI, to a fresh database of the same server.
        study2 = make_study(server, "bench_cli")
        home = Path(tmp)
        conn = open_database(db)
        conn.execute("DELETE FROM study_sync_acks")  # acknowledgements are per study anyway
        conn.close()
        env = {**os.environ, "FINGEREYE_HOME": str(home)}
        subprocess.run(
            [sys.executable, "-m", "app", "sessions", "pin", "--pin-stdin"],
            input=PIN + "\n",
            text=True,
            env=env,
            check=True,
            capture_output=True,
        )
        f = dsn_file(home / "device.dsn", study2.device)
        t0 = time.perf_counter()
        r = subprocess.run(
            [sys.executable, "-m", "app", "sessions", "sync", "--to-file", str(f), "--pin-stdin",
             "--json"], input=PIN + "\n", text=True, env=env, capture_output=True,
        )  # fmt: skip
        cli_s = time.perf_counter() - t0
        out["cli"] = {
            "exit_code": r.returncode,
            "seconds": round(cli_s, 2),
            "samples_per_s": round(samples / cli_s),
            "samples_on_server": server.sql("SELECT count(*) FROM electrode_samples", "bench_cli")[
                0
            ][0],
        }
    out["end"] = stamp()
    dm = out["device_month"]
    assert isinstance(dm, dict)
    out["target_samples_per_s"] = 50_000
    out["target_device_month_s"] = 60.0
    out["meets_targets"] = dm["samples_per_s"] >= 50_000 and dm["seconds"] <= 60.0
    return out


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
