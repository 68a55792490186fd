"""`fingereye sessions sync` against a real PostgreSQL: what lands on the study server."""

from __future__ import annotations

import json
import os
import sqlite3
import subprocess
import threading
import time
from pathlib import Path

from app.sessions import events as ev
from app.sessions.repository.sync import STREAMS, SyncSource
from app.sessions.schema import open_database
from app.sessions.writer import SessionLog
from tests.study.conftest import PIN, Study, fe_cli, make_device, sync_cli, write_dsn


def device_counts(home: Path) -> dict[str, int]:
    conn = open_database(home / "data" / "fingereye.sqlite3")
    try:
        return SyncSource(conn).counts()
    finally:
        conn.close()


def server_counts(study: Study) -> dict[str, int]:
    return {s.name: study.count(s.name) for s in STREAMS}


def test_a_sync_puts_every_record_on_the_server_once(study: Study, tmp_path: Path) -> None:
    home = make_device(tmp_path / "dev", users=("ana", "ben"), sessions=2, seconds=40)
    r = sync_cli(home, study.device_dsn, "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    on_device = device_counts(home)
    assert on_device["electrode_samples"] == 4 * 40 * 6
    # What the device holds, row for row; the audit row of this sync waits for the next one.
    on_server = server_counts(study)
    assert {k: v for k, v in on_server.items() if k != "audit_log"} == {
        k: v for k, v in on_device.items() if k != "audit_log"
    }
    assert on_server["audit_log"] == on_device["audit_log"] - 1
    assert doc["rows_new_on_server"] == sum(on_server.values())
    rows = study.sql(
        "SELECT user_name, end_reason, count(*) FROM sessions GROUP BY 1, 2 ORDER BY 1"
    )
    assert rows == [("ana", "ended", 2), ("ben", "ended", 2)]
    again = sync_cli(home, study.device_dsn, "--json")
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout)["sent"] == {"audit_log": 1}  # only the first sync's audit
    assert server_counts(study)["electrode_samples"] == on_device["electrode_samples"]
    plain = sync_cli(home, study.device_dsn)
    assert plain.returncode == 0
    assert plain.stdout.startswith("Sent 1 records to the study server")


def test_the_connection_string_never_comes_from_a_readable_file(
    study: Study, tmp_path: Path
) -> None:
    home = make_device(tmp_path / "dev", sessions=1, seconds=5)
    loose = write_dsn(tmp_path / "loose.dsn", study.device_dsn.read_text().strip())
    os.chmod(loose, 0o644)
    r = sync_cli(home, loose)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [
        f"fingereye: {loose} is readable by others (mode 0644): chmod 600 {loose}"
    ]
    remote = write_dsn(tmp_path / "remote.dsn", "host=study.example.org dbname=s user=glove")
    r = sync_cli(home, remote)
    assert r.returncode == 2
    assert "add sslmode=verify-full" in r.stderr
    r = fe_cli("sessions", "sync", "--pin-stdin", home=home, stdin=PIN + "\n",
               env={"FINGEREYE_STUDY_DSN": ""})  # fmt: skip
    assert r.returncode == 2
    assert "FINGEREYE_STUDY_DSN" in r.stderr
    env_ok = fe_cli("sessions", "sync", "--pin-stdin", "--json", home=home, stdin=PIN + "\n",
                    env={"FINGEREYE_STUDY_DSN": study.device_dsn.read_text().strip()})  # fmt: skip
    assert env_ok.returncode == 0, env_ok.stderr
    wrong_pin = fe_cli("sessions", "sync", "--to-file", str(study.device_dsn), "--pin-stdin",
                       home=home, stdin="000000\n")  # fmt: skip
    assert wrong_pin.returncode == 2
    assert study.count("sessions") == 1


def test_roles_devices_only_add_and_clinicians_only_read(study: Study, tmp_path: Path) -> None:
    import psycopg

    home = make_device(tmp_path / "dev", sessions=1, seconds=5)
    assert sync_cli(home, study.device_dsn).returncode == 0
    device = study.device_dsn.read_text().strip()
    clinician = study.clinician_dsn.read_text().strip()
    for statement in ("SELECT count(*) FROM sessions", "UPDATE sessions SET mode = 'x'",
                      "DELETE FROM electrode_samples"):  # fmt: skip
        with psycopg.connect(device) as c:
            try:
                c.execute(statement)
            except psycopg.errors.InsufficientPrivilege:
                continue
            raise AssertionError(f"a device role could run {statement}")
    with psycopg.connect(clinician) as c:
        assert c.execute("SELECT count(*) FROM sessions").fetchone() == (1,)
        try:
            c.execute("INSERT INTO enrolments VALUES ('x', 1, 'u', 'P1', 0)")
        except psycopg.errors.InsufficientPrivilege:
            pass
        else:
            raise AssertionError("a clinician role could add rows")
    # The clinician's role cannot push either (the one new row is the last sync's audit).
    r = sync_cli(home, study.clinician_dsn)
    assert r.returncode == 1
    assert r.stderr.strip().splitlines() == [
        "fingereye: the study server refused this role: permission denied for table audit_log"
    ]


def test_a_live_session_waits_until_it_is_final(study: Study, tmp_path: Path) -> None:
    home = make_device(tmp_path / "dev", sessions=1, seconds=5)
    log = SessionLog(home / "data" / "fingereye.sqlite3")
    s = log.start(ev.SessionStart("ana", "glove", {}, "braille"))
    for i in range(10):
        s.record(ev.ElectrodeSummary(1, 1.0, 1.5, 70.0, 40.0, t_unix_s=time.time() + i))
    assert log.flush(10)
    assert sync_cli(home, study.device_dsn).returncode == 0
    # Its samples are on the server already; the session's row (still changing) is not.
    assert study.count("sessions") == 1
    assert study.count("electrode_samples") == 5 * 6 + 10
    s.end("ended")
    assert log.close()
    assert sync_cli(home, study.device_dsn).returncode == 0
    assert study.sql("SELECT count(*), count(ended_unix_s) FROM sessions") == [(2, 2)]


def test_network_down_reading_goes_on_and_the_next_sync_sends_all(
    study: Study, tmp_path: Path
) -> None:
    home = make_device(tmp_path / "dev", sessions=1, seconds=5)
    db = home / "data" / "fingereye.sqlite3"
    bad_host = write_dsn(tmp_path / "bad.dsn", "host=127.0.0.1 port=1 dbname=s user=glove")
    # A reading session goes on while syncs fail.
    log = SessionLog(db)
    s = log.start(ev.SessionStart("ana", "glove", {}, "braille"))
    failures: list[subprocess.CompletedProcess[str]] = []

    def syncs() -> None:
        for _ in range(3):
            failures.append(sync_cli(home, bad_host))

    t = threading.Thread(target=syncs)
    t.start()
    n = 0
    while t.is_alive() or n < 200:
        s.record(ev.ElectrodeSummary(1, 1.0, 1.5, 70.0, 40.0, t_unix_s=time.time()))
        n += 1
        time.sleep(0.005)
    t.join()
    s.end("ended")
    assert log.close()
    assert log.failing is None
    for r in failures:
        assert r.returncode == 7
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1
        assert lines[0].startswith("fingereye: cannot reach the study server (s on 127.0.0.1:1)")
        assert lines[0].endswith("nothing was lost, run the sync again later")
    conn = sqlite3.connect(db)
    assert conn.execute("SELECT count(*) FROM electrode_samples").fetchone() == (5 * 6 + n,)
    conn.close()
    # The server stopped mid-study: the same one-line error, then everything once it is back.
    study.server.stop()
    try:
        down = sync_cli(home, study.device_dsn)
        assert down.returncode == 7
        assert len(down.stderr.strip().splitlines()) == 1
    finally:
        study.server.restart_stopped()
    up = sync_cli(home, study.device_dsn)
    assert up.returncode == 0, up.stderr
    assert study.count("electrode_samples") == 5 * 6 + n
    assert study.count("sessions") == 2


def test_a_batch_sent_again_after_a_lost_acknowledgement_is_kept_once(
    study: Study, tmp_path: Path
) -> None:
    home = make_device(tmp_path / "dev", sessions=1, seconds=30)
    assert sync_cli(home, study.device_dsn).returncode == 0
    db = home / "data" / "fingereye.sqlite3"
    # As if the sync died after the server's COMMIT and before the device noted it; and the
    # device has recorded more since.
    conn = sqlite3.connect(db)
    conn.execute("DELETE FROM study_sync_acks")
    conn.commit()
    conn.close()
    log = SessionLog(db)
    s = log.start(ev.SessionStart("ana", "glove", {}, "braille", time.time() - 7200))
    for i in range(25):
        s.record(ev.ElectrodeSummary(2, 1.0, 1.5, 70.0, 40.0, t_unix_s=time.time() - 7000 + i))
    s.end("ended")
    assert log.close()
    r = sync_cli(home, study.device_dsn, "--json", "--batch", "1000")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["sent"]["electrode_samples"] == 30 * 6 + 25
    assert doc["new_on_server"]["electrode_samples"] == 25
    assert doc["new_on_server"]["sessions"] == 1
    assert study.count("electrode_samples") == 30 * 6 + 25
    assert study.sql("SELECT count(DISTINCT (device_uid, seq)) FROM electrode_samples") == [
        (30 * 6 + 25,)
    ]
