"""Exporting one million electrode samples to CSV and to JSON (target: <= 10 s each).

The database holds 48 sessions of a user reading 58 minutes each with six electrodes
(one summary per electrode per second: 1,002,240 samples) plus their words. Building it is
not timed; each export is, from the command's call to the file being complete on disk.
"""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

from app.sessions.export import export_csv, export_json
from app.sessions.schema import open_database
from app.sessions.store import SessionStore, Viewer

SESSIONS = 48
SECONDS = 58 * 60
ELECTRODES = 6


def build(db: Path) -> int:
    conn = open_database(db)
    t_start = time.time() - SESSIONS * 86400
    samples = 0
    conn.execute("BEGIN")
    for n in range(SESSIONS):
        t0 = t_start + n * 86400
        cur = conn.execute(
            "INSERT INTO sessions (user, device_id, mode, profile_json, started_unix_s,"
            " last_seen_unix_s, ended_unix_s, end_reason)"
            " VALUES ('bench', 'glove-1', 'braille', '{}', ?, ?, ?, 'ended')",
            (t0, t0 + SECONDS, t0 + SECONDS),
        )
        sid = cur.lastrowid
        conn.executemany(
            "INSERT INTO electrode_samples VALUES (?, ?, ?, ?, ?, ?, ?)",
            (
                (sid, t0 + s, e, 1.0 + 0.01 * e, 1.6, 72.5, 40.0 + e + (s % 7) * 0.1)
                for s in range(SECONDS)
                for e in range(1, ELECTRODES + 1)
            ),
        )
        conn.executemany(
            "INSERT INTO words VALUES (?, ?, ?, ?)",
            ((sid, t0 + 0.8 * i, f"word{i % 500}", "1 3 5") for i in range(SECONDS)),
        )
        samples += SECONDS * ELECTRODES
    conn.execute("COMMIT")
    conn.close()
    return samples


def main() -> dict[str, object]:
    with tempfile.TemporaryDirectory() as tmp:
        db = Path(tmp) / "fe.sqlite3"
        t0 = time.perf_counter()
        samples = build(db)
        build_s = time.perf_counter() - t0
        conn = open_database(db)
        store = SessionStore(conn, Viewer.clinician())
        out: dict[str, object] = {"samples": samples, "build_s": round(build_s, 2)}
        for name, fn in (("csv", export_csv), ("json", export_json)):
            target = Path(tmp) / f"export.{name}"
            t0, cpu0 = time.perf_counter(), time.process_time()
            counts = fn(store, target)
            elapsed = time.perf_counter() - t0
            out[f"{name}_s"] = round(elapsed, 2)
            # CPU time too: on a shared machine the wall time also counts the others' load.
            out[f"{name}_cpu_s"] = round(time.process_time() - cpu0, 2)
            out[f"{name}_rows"] = counts["rows"]
            out[f"{name}_mb"] = round(target.stat().st_size / 1e6, 1)
            target.unlink()
        conn.close()
    out["target_s"] = 10.0
    out["meets_target"] = max(float(out["csv_s"]), float(out["json_s"])) <= 10.0  # type: ignore[arg-type]
    return out


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
