"""100 SIGKILLs of `fingereye sessions sync` at random moments, then a clean sync
(target: 0 rows lost, 0 duplicated, counted on the server against the device).

Each round starts the real CLI on a device of 60 h of samples (batches of 500 rows), waits
until that run has moved the acknowledgement on (so the kill lands mid-transfer whatever the
machine's load), sleeps a random 0-0.5 s and kills it. After each kill the server's rows are
compared with the device's acknowledgement: more rows than acknowledged means the kill fell
after a batch's COMMIT and before its acknowledgement (the case ON CONFLICT DO NOTHING is for).
"""

from __future__ import annotations

import json
import os
import random
import signal
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from app.sessions.repository.sync import STREAMS, SyncSource
from app.sessions.schema import open_database
from benchmarks._study import build_device, dsn_file, make_study, stamp
from tests.pg_server import find_bin_dir, throwaway_server

KILLS = int(os.environ.get("STUDY_KILLS", "100"))
HOURS = float(os.environ.get("STUDY_KILL_HOURS", "60"))
BATCH = 500
PIN = "739146"


def acked(db: Path) -> int:
    conn = sqlite3.connect(db)
    try:
        row = conn.execute(
            "SELECT acked_seq FROM study_sync_acks WHERE stream = 'electrode_samples'"
        ).fetchone()
    except sqlite3.OperationalError:
        return 0
    finally:
        conn.close()
    return int(row[0]) if row else 0


def main() -> dict[str, object]:
    if find_bin_dir() is None:
        return {"skipped": "PostgreSQL (Debian package postgresql) is not installed"}
    out: dict[str, object] = {"start": stamp(), "kills_wanted": KILLS}
    rng = random.Random(100)
    with tempfile.TemporaryDirectory() as tmp, throwaway_server(fsync=True) as server:
        home = Path(tmp)
        db = home / "data" / "fingereye.sqlite3"
        db.parent.mkdir()
        out["samples"] = build_device(db, HOURS)
        study = make_study(server, "kills")
        env = {**os.environ, "FINGEREYE_HOME": str(home)}
        subprocess.run(
            [sys.executable, "-m", "app", "sessions", "pin", "--pin-stdin"],
            input=PIN + "\n",
            text=True,
            env=env,
            check=True,
            capture_output=True,
        )
        f = dsn_file(home / "device.dsn", study.device)
        cmd = [sys.executable, "-m", "app", "sessions", "sync", "--to-file", str(f),
               "--pin-stdin", "--batch", str(BATCH)]  # fmt: skip
        kills = after_commit = finished_first = 0
        t_start = time.monotonic()
        while kills < KILLS:
            before = acked(db)
            proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                    stderr=subprocess.DEVNULL, text=True, env=env)  # fmt: skip
            assert proc.stdin is not None
            proc.stdin.write(PIN + "\n")
            proc.stdin.close()
            while acked(db) == before and proc.poll() is None:
                time.sleep(0.005)
            time.sleep(rng.uniform(0.0, 0.5))
            if proc.poll() is not None:
                finished_first += 1
                break  # everything was sent before the kill: the device is exhausted
            proc.send_signal(signal.SIGKILL)
            proc.wait()
            kills += 1
            on_server = server.sql("SELECT count(*) FROM electrode_samples", "kills")[0][0]
            if on_server > acked(db):  # type: ignore[operator]
                after_commit += 1
        out["kills"] = kills
        out["kills_after_commit_before_ack"] = after_commit
        out["samples_on_server_after_kills"] = server.sql(
            "SELECT count(*) FROM electrode_samples", "kills"
        )[0][0]
        out["kill_rounds_s"] = round(time.monotonic() - t_start, 1)
        final = subprocess.run(cmd, input=PIN + "\n", text=True, env=env, capture_output=True)
        out["clean_sync_exit_code"] = final.returncode
        conn = open_database(db)
        source = SyncSource(conn)
        uid = source.device_uid()
        lost = dup = 0
        per_stream: dict[str, dict[str, int]] = {}
        for s in STREAMS:
            device = {int(r[0]) for r in conn.execute(f"SELECT {s.key} FROM {s.table}")}
            rows = server.sql(
                f"SELECT seq, count(*) FROM {s.name} WHERE device_uid = '{uid}' GROUP BY seq",
                "kills",
            )
            on_server = {int(r[0]): int(r[1]) for r in rows}  # type: ignore[call-overload]
            missing = len(device - set(on_server))
            if s.name == "audit_log":
                missing = max(0, missing - 1)  # the clean sync's own audit row goes next time
            doubled = sum(n - 1 for n in on_server.values() if n > 1)
            foreign = len(set(on_server) - device)
            lost += missing
            dup += doubled + foreign
            per_stream[s.name] = {"device": len(device), "server": sum(on_server.values())}
        conn.close()
        out["per_stream"] = per_stream
        out["lost"] = lost
        out["duplicated"] = dup
    out["end"] = stamp()
    out["meets_target"] = lost == 0 and dup == 0 and kills == KILLS
    return out


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
