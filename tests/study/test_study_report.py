"""`fingereye study report`: per participant and week, across devices, from the server."""

from __future__ import annotations

import csv
import datetime as dt
import json
import stat
from pathlib import Path

from tests.study.conftest import PIN, Study, fe_cli, make_device, sync_cli, write_dsn


def enrol(home: Path, user: str, code: str) -> None:
    r = fe_cli("study", "enrol", "--user", user, "--participant", code, "--pin-stdin",
               home=home, stdin=PIN + "\n")  # fmt: skip
    assert r.returncode == 0, r.stderr


def monday_noon(weeks_ago: int) -> float:
    today = dt.datetime.now(dt.UTC).replace(hour=12, minute=0, second=0, microsecond=0)
    monday = today - dt.timedelta(days=today.weekday(), weeks=weeks_ago)
    return monday.timestamp()


def test_one_participant_on_two_gloves_is_one_participant(study: Study, tmp_path: Path) -> None:
    t0 = monday_noon(3)
    # Ana reads on glove A in week 1, on glove B in weeks 1 and 2; Ben only on glove A;
    # glove B's "ben" is not enrolled, and is not merged with glove A's Ben.
    a = make_device(tmp_path / "a", users=("ana", "ben"), sessions=2, seconds=120, t0=t0)
    b = make_device(tmp_path / "b", users=("ana", "ben"), sessions=2, seconds=60, t0=t0 + 7 * 86400)
    enrol(a, "ana", "P001")
    enrol(b, "ana", "P001")
    enrol(a, "ben", "P002")
    for home in (a, b):
        r = sync_cli(home, study.device_dsn)
        assert r.returncode == 0, r.stderr
    out = tmp_path / "report.html"
    table = tmp_path / "weeks.csv"
    r = fe_cli("study", "report", "--from-file", str(study.clinician_dsn), "--out", str(out),
               "--csv", str(table), "--json", home=tmp_path / "clinician")  # fmt: skip
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    by = {(w["participant"], w["week"]): w for w in doc["weeks"]}
    who = sorted({w["participant"] for w in doc["weeks"]})
    assert who[:2] == ["P001", "P002"] and len(who) == 3 and who[2].startswith("ben@")
    assert doc["participants"] == 3
    p1 = [by[k] for k in sorted(by) if k[0] == "P001"]
    # Week 1: glove A's two sessions (days 0 and 1); week 2: glove B's two (days 7 and 8).
    assert [w["sessions"] for w in p1] == [2, 2]
    assert [w["session_minutes"] for w in p1] == [4.0, 2.0]
    assert [len(w["devices"]) for w in p1] == [1, 1] and p1[0]["devices"] != p1[1]["devices"]
    for w in p1:
        assert w["faults"] == 2 and w["adverse_events"] == 2 and w["limit_events"] == 2
        assert w["comfort_mean"] == 4.0
        assert w["max_current_ma"] == 1.9
        assert w["mean_current_ma"] == round(sum(1.0 + 0.1 * e for e in range(1, 7)) / 6, 3)
        assert w["mean_impedance_kohm"] == 43.5
    assert p1[0]["words"] == 2 * 60 and p1[0]["reading_speed_wpm"] == 30.0
    # The HTML: one section per participant, with its plots and a table a screen reader reads.
    text = out.read_text()
    assert text.count("<section><h2>Participant ") == 3
    assert text.count("<svg") == 3 * 6
    assert 'aria-label="Minutes of reading sessions per week."' in text
    assert stat.S_IMODE(out.stat().st_mode) == 0o600
    rows = list(csv.DictReader(table.open()))
    assert len(rows) == len(doc["weeks"])
    assert {r["participant"] for r in rows} == set(who)
    assert [r["session_minutes"] for r in rows if r["participant"] == "P001"] == ["4.0", "2.0"]


def test_a_report_needs_a_target_and_a_schema(study: Study, pg_empty: Path, tmp_path: Path) -> None:
    r = fe_cli("study", "report", "--from-file", str(study.clinician_dsn), home=tmp_path / "c")
    assert r.returncode == 5
    assert r.stderr.strip().splitlines() == [
        "fingereye: say what to make: --out report.html, --csv FILE and/or --json"
    ]
    r = fe_cli("study", "report", "--from-file", str(pg_empty), "--json", home=tmp_path / "c")
    assert r.returncode == 1
    assert r.stderr.strip().splitlines() == [
        "fingereye: the study server has no Finger-Eye schema yet: run `fingereye study init`"
    ]
    down = write_dsn(tmp_path / "down.dsn", "host=127.0.0.1 port=1 dbname=s user=dr")
    r = fe_cli("study", "report", "--from-file", str(down), "--json", home=tmp_path / "c")
    assert r.returncode == 7
    assert len(r.stderr.strip().splitlines()) == 1
    assert r.stderr.startswith("fingereye: cannot reach the study server (s on 127.0.0.1:1)")


def test_init_is_versioned_and_runs_once(study: Study, tmp_path: Path) -> None:
    again = fe_cli("study", "init", "--to-file", str(study.owner_dsn), "--json", home=tmp_path)
    assert again.returncode == 0, again.stderr
    doc = json.loads(again.stdout)
    assert doc["schema_version_before"] == doc["schema_version"] == 1
    assert study.sql("SELECT version, name FROM study_schema_migrations") == [(1, "001_init.sql")]
    # A device's role may not change the schema: one line, no traceback.
    r = fe_cli("study", "init", "--to-file", str(study.device_dsn), home=tmp_path)
    assert r.returncode == 1
    assert (
        r.stderr.strip()
        .splitlines()[0]
        .startswith("fingereye: this role may not change the study schema: permission denied")
    )
