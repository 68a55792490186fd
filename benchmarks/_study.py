"""Shared set-up of the study benchmarks: a device's month of sessions and a study server."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path

from app.sessions.schema import open_database
from app.study import server as study_server
from tests.pg_server import PgServer

SAMPLES_PER_S = 10
ELECTRODES = 6


def stamp() -> dict[str, str]:
    return {
        "utc": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
        "loadavg": " ".join(Path("/proc/loadavg").read_text().split()[:3]),
    }


def build_device(db: Path, hours: float, t0: float | None = None, session_h: float = 1.0) -> int:
    """Sessions of one user totalling ``hours``, 10 electrode samples a second, a word every
    0.8 s, a comfort rating, a fault and a limit warning each; returns the samples written.

    Written straight into the device's tables (building is not what is measured).
    """
    conn = open_database(db)
    sessions = max(1, round(hours / session_h))
    seconds = int(hours * 3600 / sessions)
    start = time.time() - 40 * 86400 if t0 is None else t0
    samples = 0
    conn.execute("BEGIN")
    for n in range(sessions):
        t = start + n * 86400
        sid = conn.execute(
            "INSERT INTO sessions (user, device_id, mode, profile_json, started_unix_s,"
            " last_seen_unix_s, ended_unix_s, end_reason)"
            " VALUES ('ana', 'glove-1', 'braille', '{}', ?, ?, ?, 'ended')",
            (t, t + seconds, t + seconds),
        ).lastrowid
        conn.executemany(
            "INSERT INTO electrode_samples VALUES (?, ?, ?, ?, ?, ?, ?)",
            (
                (sid, t + k / SAMPLES_PER_S, k % ELECTRODES + 1, 1.0 + 0.01 * (k % 7), 1.6,
                 72.5, 40.0 + (k % 11) * 0.1)
                for k in range(seconds * SAMPLES_PER_S)
            ),
        )  # fmt: skip
        conn.executemany(
            "INSERT INTO words VALUES (?, ?, ?, ?)",
            ((sid, t + 0.8 * i, f"word{i % 500}", "1 3 5") for i in range(int(seconds / 0.8))),
        )
        conn.execute("INSERT INTO comfort_ratings VALUES (?, ?, 4, 'key')", (sid, t + 60))
        conn.execute(
            "INSERT INTO session_events VALUES (?, ?, 'fault', 'E_IMP', 'dot 3', NULL, 3)",
            (sid, t + 120),
        )
        samples += seconds * SAMPLES_PER_S
    conn.execute("COMMIT")
    conn.close()
    return samples


@dataclass
class StudyDb:
    server: PgServer
    name: str
    owner: str
    device: str


def make_study(server: PgServer, name: str) -> StudyDb:
    owner = server.create_database(name)
    with study_server.connect(owner) as pg:
        study_server.migrate(pg)
    server.sql(
        f"DO $$ BEGIN IF NOT EXISTS (SELECT 1 FROM pg_roles WHERE rolname = 'glove_{name}')"
        f" THEN CREATE ROLE glove_{name} LOGIN IN ROLE fingereye_device; END IF; END $$",
        name,
    )
    return StudyDb(server, name, owner, server.dsn(name, f"glove_{name}"))


def dsn_file(path: Path, dsn: str) -> Path:
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "w") as f:
        f.write(dsn + "\n")
    return path
