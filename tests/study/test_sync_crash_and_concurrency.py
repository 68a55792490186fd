"""Real SIGKILLs of a real sync, and many devices syncing at once: nothing lost, nothing twice."""

from __future__ import annotations

import json
import os
import random
import signal
import sqlite3
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from app.sessions.repository.sync import STREAMS, SyncSource
from app.sessions.schema import open_database
from tests.study.conftest import PIN, Study, fe_cli, make_device, sync_cli


def device_rows(home: Path) -> dict[str, set[int]]:
    """Every row's per-device sequence, per stream, as the device holds them."""
    conn = open_database(home / "data" / "fingereye.sqlite3")
    try:
        SyncSource(conn)
        return {
            s.name: {int(r[0]) for r in conn.execute(f"SELECT {s.key} FROM {s.table}")}
            for s in STREAMS
        }
    finally:
        conn.close()


def acked_samples(home: Path) -> int:
    conn = sqlite3.connect(home / "data" / "fingereye.sqlite3")
    try:
        row = conn.execute(
            "SELECT acked_seq FROM study_sync_acks WHERE stream = 'electrode_samples'"
        ).fetchone()
    except sqlite3.OperationalError:  # the table is not made yet
        return 0
    finally:
        conn.close()
    return int(row[0]) if row else 0


def device_uid(home: Path) -> str:
    conn = open_database(home / "data" / "fingereye.sqlite3")
    try:
        return SyncSource(conn).device_uid()
    finally:
        conn.close()


def assert_server_matches(study: Study, home: Path, audit_behind: int = 1) -> None:
    """Counted on the server against the device: no row missing, none twice, none foreign."""
    uid = device_uid(home)
    on_device = device_rows(home)
    for s in STREAMS:
        seqs = [
            int(r[0])  # type: ignore[call-overload]
            for r in study.sql(f"SELECT seq FROM {s.name} WHERE device_uid = '{uid}'")
        ]
        assert len(seqs) == len(set(seqs)), f"{s.name}: duplicated rows"
        expected = on_device[s.name]
        if s.name == "audit_log":  # the last sync's own audit row goes with the next sync
            assert set(seqs) <= expected and len(expected - set(seqs)) <= audit_behind
        else:
            assert set(seqs) == expected, f"{s.name}: {len(expected - set(seqs))} lost"


def test_five_random_sigkills_then_a_clean_sync_lose_and_double_nothing(
    study: Study, tmp_path: Path
) -> None:
    # Big enough that a sync on a quiet machine is still under way when it is killed.
    home = make_device(tmp_path / "dev", users=("ana", "ben"), sessions=3, seconds=1800)
    rng = random.Random(17)
    killed = 0
    for _ in range(5):
        proc = subprocess.Popen(
            [sys.executable, "-m", "app", "--home", str(home), "sessions", "sync", "--to-file",
             str(study.device_dsn), "--pin-stdin", "--batch", "200"],
            stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
            env={**os.environ, "FINGEREYE_HOME": str(home)},
        )  # fmt: skip
        assert proc.stdin is not None
        proc.stdin.write(PIN + "\n")
        proc.stdin.close()
        # Mid-transfer, whatever the machine's load: once this sync has moved the device's
        # acknowledgement on, at a random moment of the next batches.
        before = acked_samples(home)
        deadline = time.monotonic() + 90
        while acked_samples(home) == before and proc.poll() is None:
            assert time.monotonic() < deadline, "the sync made no progress"
            time.sleep(0.01)
        time.sleep(rng.uniform(0.0, 0.05))
        if proc.poll() is None:
            proc.send_signal(signal.SIGKILL)
            killed += 1
        proc.wait(30)
    assert killed >= 3, "the syncs ended before they could be killed: make the device bigger"
    assert study.count("electrode_samples") > 0
    final = sync_cli(home, study.device_dsn, "--batch", "200", "--json")
    assert final.returncode == 0, final.stderr
    assert json.loads(final.stdout)["rows_sent"] > 1  # the kills left it work to do
    # Each kill loses its audit row (the sync never got to write it); the clean one adds one.
    assert_server_matches(study, home)


def test_devices_syncing_at_once_all_land(study: Study, tmp_path: Path) -> None:
    homes = [
        make_device(tmp_path / f"dev{n}", sessions=1, seconds=60, t0=time.time() - 86400 * 3)
        for n in range(4)
    ]
    with ThreadPoolExecutor(len(homes) + 1) as pool:
        # The first device twice at once, too: two syncs of one log keep one copy.
        runs = list(pool.map(lambda h: sync_cli(h, study.device_dsn, "--batch", "100"),
                             [*homes, homes[0]]))  # fmt: skip
    for r in runs:
        assert r.returncode == 0, r.stderr
    for h in homes:
        assert_server_matches(study, h, audit_behind=2)
    assert study.count("electrode_samples") == 4 * 60 * 6
    assert study.sql("SELECT count(DISTINCT device_uid) FROM sessions") == [(4,)]


def test_a_new_study_server_gets_everything_from_the_start(study: Study, tmp_path: Path) -> None:
    home = make_device(tmp_path / "dev", sessions=1, seconds=10)
    assert sync_cli(home, study.device_dsn).returncode == 0
    # Another study (a new server): acknowledgements are kept per study, so all of it goes.
    other = study.server.create_database(f"{study.dbname}_b")
    owner = tmp_path / "owner_b.dsn"
    owner.write_text(other + "\n")
    owner.chmod(0o600)
    assert fe_cli("study", "init", "--to-file", str(owner), home=tmp_path / "o").returncode == 0
    r = sync_cli(home, owner, "--json")
    assert r.returncode == 0, r.stderr
    assert study.server.sql("SELECT count(*) FROM electrode_samples", f"{study.dbname}_b") == [
        (60,)
    ]
