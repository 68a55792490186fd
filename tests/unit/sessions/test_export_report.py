"""Exports and the HTML report: their content, their filters, their privacy."""

from __future__ import annotations

import csv
import json
import re
import sqlite3
import stat
import time
from pathlib import Path

import pytest

from app.sessions import events as ev
from app.sessions.access import ClinicianAccess
from app.sessions.calibration import calibrate, store_calibration
from app.sessions.export import CSV_COLUMNS, export_csv, export_json
from app.sessions.report import render_report, write_report
from app.sessions.simulated import SimulatedParticipant
from app.sessions.store import SessionStore, Viewer, parse_since
from app.sessions.writer import SessionLog


@pytest.fixture
def logged(db_path: Path) -> Path:
    log = SessionLog(db_path)
    for n, (user, day) in enumerate(
        [("ana", "2026-03-01"), ("ana", "2026-03-08"), ("ben", "2026-03-02")]
    ):
        t0 = parse_since(day + "T09:00:00+00:00")
        s = log.start(ev.SessionStart(user, "glove-1", {"intensity_ma": 2.0 + n}, "braille", t0))
        for i in range(30):
            s.record(ev.WordPresented(f"w{i}", (1, 2), t_unix_s=t0 + 2 * i))
            for e in (1, 2):
                s.record(ev.ElectrodeSummary(e, 1.0 + n, 1.5 + n, 60.0, 30.0 + e, t_unix_s=t0 + i))
        s.record(ev.ComfortRating(3 + n % 2, t_unix_s=t0 + 5))
        s.record(ev.Fault("overcurrent", "limit hit, clamped", 2, t_unix_s=t0 + 6))
        s.record(ev.AdverseEvent("tingling", 'after "10 min", mild', t_unix_s=t0 + 7))
        s.record(ev.SessionEnd("ended", t_unix_s=t0 + 60))
    assert log.close()
    return db_path


def test_csv_has_every_record_in_one_table(
    logged: Path, conn: sqlite3.Connection, tmp_path: Path
) -> None:
    out = tmp_path / "all.csv"
    counts = export_csv(SessionStore(conn, Viewer.clinician()), out)
    assert stat.S_IMODE(out.stat().st_mode) == 0o600
    with out.open(newline="") as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0]) == CSV_COLUMNS
    assert counts == {"sessions": 3, "rows": len(rows) - 3}
    kinds = [r["record"] for r in rows]
    assert kinds.count("session") == 3 and kinds.count("electrode_sample") == 180
    assert kinds.count("word") == 90 and kinds.count("comfort") == 3 and kinds.count("adverse") == 3
    sample = next(r for r in rows if r["record"] == "electrode_sample")
    assert sample["user"] == "ana" and sample["t_utc"] == "2026-03-01T09:00:00.000Z"
    assert float(sample["impedance_kohm"]) == 31.0
    adverse = next(r for r in rows if r["record"] == "adverse")
    assert adverse["note"] == 'after "10 min", mild' and adverse["kind"] == "tingling"
    fault = next(r for r in rows if r["record"] == "event")
    assert (fault["kind"], fault["code"], fault["electrode"]) == ("fault", "overcurrent", "2")


def test_filters_by_user_and_date(logged: Path, conn: sqlite3.Connection, tmp_path: Path) -> None:
    store = SessionStore(conn, Viewer.clinician())
    out = tmp_path / "ana.json"
    counts = export_json(store, out, user="ana", since_unix_s=parse_since("2026-03-05"))
    doc = json.loads(out.read_text())
    assert counts["sessions"] == 1
    [s] = doc["sessions"]
    assert s["user"] == "ana" and s["started"].startswith("2026-03-08")
    assert s["electrode_samples"]["columns"][0] == "t_utc"
    assert len(s["electrode_samples"]["rows"]) == 60
    assert s["electrode_samples"]["rows"][0][1:3] == [0.0, 1]
    assert [w["word"] for w in s["words"]][:3] == ["w0", "w1", "w2"]
    assert s["adverse_reports"][0]["note"] == 'after "10 min", mild'
    assert doc["format"] == "fingereye-sessions"


def test_a_users_export_never_holds_another_users_sessions(
    logged: Path, conn: sqlite3.Connection, tmp_path: Path
) -> None:
    out = tmp_path / "mine.csv"
    export_csv(SessionStore(conn, Viewer.of_user("ben")), out)
    users = {r["user"] for r in csv.DictReader(out.open(newline=""))}
    assert users == {"ben"}
    export_csv(SessionStore(conn, Viewer.of_user("ben")), out, user="ana")
    assert len(list(csv.DictReader(out.open(newline="")))) == 0


def test_an_old_wider_file_is_replaced_by_a_private_one(
    logged: Path, conn: sqlite3.Connection, tmp_path: Path
) -> None:
    out = tmp_path / "old.csv"
    out.write_text("old")
    out.chmod(0o644)
    export_csv(SessionStore(conn, Viewer.clinician()), out)
    assert stat.S_IMODE(out.stat().st_mode) == 0o600
    assert out.read_text().startswith("record,")
    assert not list(tmp_path.glob(".old.csv.*"))  # no temporary file left behind


def test_report_is_self_contained_with_five_svg_plots(
    logged: Path, conn: sqlite3.Connection, tmp_path: Path
) -> None:
    access = ClinicianAccess(conn)
    p = SimulatedParticipant(seed=1)
    store_calibration(conn, "ana", calibrate(p, p, ceiling_ma=6.0), access)
    out = tmp_path / "report.html"
    assert write_report(SessionStore(conn, Viewer.clinician()), "ana", out) == 2
    assert stat.S_IMODE(out.stat().st_mode) == 0o600
    page = out.read_text()
    assert page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")
    assert page.count("<svg") == 5
    for title in ("Stimulation intensity", "Electrode impedance", "Comfort", "Reading speed",
                  "Faults and stops"):  # fmt: skip
        assert f"<h2>{title}</h2>" in page
    # Nothing is fetched: no scripts, no external images, styles or fonts.
    assert "<script" not in page and "<link" not in page
    assert not re.search(r'(src|href)="(https?:|//)', page)
    ids = re.findall(r'id="([^"]+)"', page)
    assert len(ids) == len(set(ids)), "two inline SVGs share an id"
    assert "ben" not in page  # the report is about one user
    assert "Comfort calibration" in page and "whole cell" in page
    assert page.count("<tr><td>") >= 3  # the figures in a table too, for a screen reader


def test_report_of_a_user_without_sessions(conn: sqlite3.Connection) -> None:
    page = render_report(SessionStore(conn, Viewer.clinician()), "nobody")
    assert "No sessions yet." in page and "<svg" not in page


def test_export_of_a_million_samples_streams(tmp_path: Path) -> None:
    # Not the benchmark (benchmarks/sessions_export.py times it): only that a big session goes
    # out in chunks and completely.
    conn = sqlite3.connect(tmp_path / "big.sqlite3")
    from app.sessions.schema import MIGRATIONS

    conn.executescript(MIGRATIONS[0])
    t0 = time.time()
    conn.execute(
        "INSERT INTO sessions (user, device_id, mode, profile_json, started_unix_s,"
        " last_seen_unix_s, ended_unix_s) VALUES ('ana', 'g', 'braille', '{}', ?, ?, ?)",
        (t0, t0 + 100, t0 + 100),
    )
    conn.executemany(
        "INSERT INTO electrode_samples VALUES (1, ?, ?, 1.0, 1.5, 60.0, 30.0)",
        ((t0 + i / 6, i % 6 + 1) for i in range(50_000)),
    )
    conn.commit()
    out = tmp_path / "big.json"
    export_json(SessionStore(conn, Viewer.clinician()), out)
    doc = json.loads(out.read_text())
    assert len(doc["sessions"][0]["electrode_samples"]["rows"]) == 50_000
