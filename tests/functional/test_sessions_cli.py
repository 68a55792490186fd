"""`fingereye sessions ...` as a clinician uses it: PIN, list, show, export, report, limits."""

from __future__ import annotations

import csv
import json
import os
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from app.sessions import events as ev
from app.sessions.writer import SessionLog

PIN = "739146"


def fe(*args: str, stdin: str = "", home: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "app", "--home", str(home), "sessions", *args],
        input=stdin,
        capture_output=True,
        text=True,
        timeout=60,
        env={**os.environ, "FINGEREYE_HOME": str(home)},
    )


@pytest.fixture
def home(fe_home: Path) -> Path:
    db = fe_home / "data" / "fingereye.sqlite3"
    log = SessionLog(db)
    t0 = time.time() - 3600
    for n, user in enumerate(("ana", "ben")):
        s = log.start(ev.SessionStart(user, "glove-3", {"intensity_ma": 2.0}, "both", t0 + n))
        for i in range(12):
            s.record(ev.WordPresented(f"word{i}", t_unix_s=t0 + n + 5 * i))
            s.record(ev.ElectrodeSummary(1, 1.2, 1.8, 70.0, 45.0, t_unix_s=t0 + n + 5 * i))
        s.record(ev.ComfortRating(4, t_unix_s=t0 + 10))
        s.record(ev.AdverseEvent("pain", "sharp at dot 3", t_unix_s=t0 + 20))
        s.record(ev.SessionEnd("ended", t_unix_s=t0 + n + 60))
    assert log.close()
    assert fe("pin", "--pin-stdin", stdin=PIN + "\n", home=fe_home).returncode == 0
    return fe_home


def test_without_a_pin_nothing_is_shown(fe_home: Path) -> None:
    r = fe("list", "--pin-stdin", stdin="1234\n", home=fe_home)
    assert r.returncode == 2
    assert r.stderr.strip() == (
        "fingereye: no clinician PIN is set yet: set one with `fingereye sessions pin`"
    )
    assert r.stdout == ""


def test_list_and_show_as_json(home: Path) -> None:
    r = fe("list", "--json", "--pin-stdin", stdin=PIN + "\n", home=home)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert [(s["user"], s["words_presented"], s["status"]) for s in doc["sessions"]] == [
        ("ana", 12, "ended"),
        ("ben", 12, "ended"),
    ]
    assert doc["sessions"][0]["reading_speed_wpm"] == pytest.approx(12.0)
    only_ben = json.loads(fe("list", "--json", "--user", "ben", "--pin-stdin", stdin=PIN + "\n",
                             home=home).stdout)  # fmt: skip
    assert [s["user"] for s in only_ben["sessions"]] == ["ben"]
    sid = doc["sessions"][0]["id"]
    shown = fe("show", str(sid), "--json", "--pin-stdin", stdin=PIN + "\n", home=home)
    detail = json.loads(shown.stdout)
    assert detail["adverse_reports"] == [
        {"t": detail["adverse_reports"][0]["t"], "kind": "pain", "note": "sharp at dot 3"}
    ]
    assert detail["profile"] == {"intensity_ma": 2.0}
    plain = fe("show", str(sid), "--pin-stdin", stdin=PIN + "\n", home=home)
    assert "ADVERSE pain" in plain.stdout and "sharp at dot 3" in plain.stdout


def test_wrong_pin_is_refused_and_then_locked(home: Path) -> None:
    results = [fe("list", "--pin-stdin", stdin="000000\n", home=home) for _ in range(3)]
    assert [r.returncode for r in results] == [2, 2, 2]
    assert results[0].stderr.strip() == "fingereye: wrong clinician PIN"
    assert results[2].stderr.startswith("fingereye: too many wrong PINs: try again in")
    locked = fe("list", "--pin-stdin", stdin=PIN + "\n", home=home)
    assert locked.returncode == 2 and "too many wrong PINs" in locked.stderr
    assert "Traceback" not in locked.stderr


def test_missing_session_and_bad_date_are_one_line_errors(home: Path) -> None:
    r = fe("show", "999", "--pin-stdin", stdin=PIN + "\n", home=home)
    assert (r.returncode, r.stderr.strip()) == (5, "fingereye: no session 999")
    r = fe("list", "--since", "yesterday-ish", "--pin-stdin", stdin=PIN + "\n", home=home)
    assert r.returncode == 5 and r.stderr.count("\n") == 1 and "--since" in r.stderr


def test_export_csv_and_json_and_report(home: Path, tmp_path: Path) -> None:
    out = tmp_path / "ana.csv"
    r = fe("export", "--csv", "--out", str(out), "--user", "ana", "--pin-stdin",
           stdin=PIN + "\n", home=home)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert stat.S_IMODE(out.stat().st_mode) == 0o600
    rows = list(csv.DictReader(out.open(newline="")))
    assert {row["user"] for row in rows} == {"ana"}
    assert sum(row["record"] == "word" for row in rows) == 12
    js = tmp_path / "all.json"
    r = fe("export", "--json", "--out", str(js), "--since", "2000-01-01", "--pin-stdin",
           stdin=PIN + "\n", home=home)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert len(json.loads(js.read_text())["sessions"]) == 2
    report = tmp_path / "report.html"
    r = fe("report", "--user", "ana", "--out", str(report), "--pin-stdin", stdin=PIN + "\n",
           home=home)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert report.read_text().count("<svg") == 5
    assert r.stdout.strip() == f"Report of 1 session of ana written to {report}"
    r = fe("report", "--user", "ben", "--out", str(tmp_path / "ben.html"), "--json", "--pin-stdin",
           stdin=PIN + "\n", home=home)  # fmt: skip
    assert json.loads(r.stdout) == {"user": "ben", "out": str(tmp_path / "ben.html"), "sessions": 1}
    assert stat.S_IMODE(report.stat().st_mode) == 0o600
    bad = fe("export", "--csv", "--out", str(tmp_path / "nope" / "x.csv"), "--pin-stdin",
             stdin=PIN + "\n", home=home)  # fmt: skip
    assert bad.returncode == 5 and "no folder" in bad.stderr
    audit = json.loads(fe("audit", "--json", "--pin-stdin", stdin=PIN + "\n", home=home).stdout)
    assert [a["action"] for a in audit["audit"]] == [
        "pin_set",
        "export",
        "export",
        "report",
        "report",
    ]


def test_limits_set_and_shown(home: Path) -> None:
    r = fe("limits", "--user", "ana", "--max-session-min", "20", "--daily-min", "60",
           "--warn-min", "5,1", "--json", "--pin-stdin", stdin=PIN + "\n", home=home)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["limits"] == {
        "max_session_s": 1200.0,
        "daily_total_s": 3600.0,
        "warn_before_s": [300.0, 60.0],
    }
    shown = fe("limits", "--user", "ana", "--pin-stdin", stdin=PIN + "\n", home=home)
    assert shown.stdout.strip() == (
        "ana: session at most 20.0 min, daily at most 60.0 min, warnings 5.0 min, 1.0 min ahead"
    )
    bad = fe("limits", "--user", "ana", "--daily-min", "-3", "--pin-stdin", stdin=PIN + "\n",
             home=home)  # fmt: skip
    assert bad.returncode == 5 and bad.stderr.strip() == (
        "fingereye: --daily-min must be a number of minutes, more than 0, at most 1440 (a day)"
    )


def test_changing_the_pin(home: Path) -> None:
    r = fe("pin", "--pin-stdin", stdin=f"{PIN}\n246813\n", home=home)
    assert r.returncode == 0, r.stderr
    assert fe("list", "--pin-stdin", stdin="246813\n", home=home).returncode == 0
    assert fe("list", "--pin-stdin", stdin=PIN + "\n", home=home).returncode == 2


def test_database_is_private(home: Path) -> None:
    db = home / "data" / "fingereye.sqlite3"
    assert stat.S_IMODE(db.stat().st_mode) == 0o600


def test_help_lists_the_actions(fe_home: Path) -> None:
    r = fe("--help", home=fe_home)
    for action in ("list", "show", "export", "report", "pin", "limits", "audit"):
        assert action in r.stdout


def test_the_headless_demo_logs_its_session(fe_home: Path) -> None:
    from tests.cli_helpers import fingereye

    run = fingereye(
        "--home", str(fe_home), "demo", "--headless", "--seconds", "2", "--wpm", "120",
        "--no-speech", "--json", "--user", "dora", timeout=90,
    )  # fmt: skip
    assert run.code == 0, run.err
    presented = run.json()["words_presented"]
    assert fe("pin", "--pin-stdin", stdin=PIN + "\n", home=fe_home).returncode == 0
    listed = fe("list", "--json", "--user", "dora", "--pin-stdin", stdin=PIN + "\n", home=fe_home)
    [s] = json.loads(listed.stdout)["sessions"]
    assert s["status"] == "ended" and s["mode"] == "braille"
    assert s["words_presented"] == presented >= 2
    assert 1.5 <= s["duration_s"] <= 10


def test_an_adverse_event_found_after_the_session(home: Path) -> None:
    listed = json.loads(fe("list", "--json", "--user", "ben", "--pin-stdin", stdin=PIN + "\n",
                           home=home).stdout)  # fmt: skip
    sid = listed["sessions"][0]["id"]
    r = fe("adverse", str(sid), "--kind", "redness", "--note", "seen at the 1 h check",
           "--pin-stdin", stdin=PIN + "\n", home=home)  # fmt: skip
    assert r.returncode == 0, r.stderr
    detail = json.loads(fe("show", str(sid), "--json", "--pin-stdin", stdin=PIN + "\n",
                           home=home).stdout)  # fmt: skip
    assert [a["kind"] for a in detail["adverse_reports"]] == ["pain", "redness"]
    assert detail["adverse_events"] == 2
    audit = json.loads(fe("audit", "--json", "--user", "ben", "--pin-stdin", stdin=PIN + "\n",
                          home=home).stdout)["audit"]  # fmt: skip
    assert audit[-1]["action"] == "adverse_event" and audit[-1]["detail"]["kind"] == "redness"
    bad = fe("adverse", str(sid), "--kind", "itch", "--pin-stdin", stdin=PIN + "\n", home=home)
    assert bad.returncode == 2  # not one of the kinds: a usage error
    missing = fe("adverse", "999", "--kind", "pain", "--pin-stdin", stdin=PIN + "\n", home=home)
    assert missing.returncode == 5


def test_simulated_calibration_and_recognition_runs_store_nothing(home: Path) -> None:
    r = fe("calibrate", "--user", "ana", "--ceiling-ma", "6", "--simulated", "--seed", "2",
           "--json", "--pin-stdin", stdin=PIN + "\n", home=home)  # fmt: skip
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    # The simulated participant's threshold is 1.5 mA and its comfort maximum 4 mA.
    assert 1.4 <= doc["perception_threshold_ma"] <= 1.8
    assert 3.6 <= doc["comfort_max_ma"] <= 4.1
    assert doc["simulated"] is True and doc["calibration_id"] is None
    r = fe("recognition", "--user", "ana", "--count", "60", "--simulated", "--json",
           "--pin-stdin", stdin=PIN + "\n", home=home)  # fmt: skip
    assert r.returncode == 0, r.stderr
    test = json.loads(r.stdout)
    assert test["trials"] == 60 and 0.75 <= test["accuracy"] <= 1.0  # it reads 90 % right
    assert sum(sum(row.values()) for row in test["confusion"].values()) == 60
    plain = fe("recognition", "--user", "ana", "--kind", "words", "--count", "3", "--simulated",
               "--pin-stdin", stdin=PIN + "\n", home=home)  # fmt: skip
    assert "of 3 words right" in plain.stdout and "simulated, not stored" in plain.stdout
    audit = json.loads(fe("audit", "--json", "--pin-stdin", stdin=PIN + "\n", home=home).stdout)
    assert [a["action"] for a in audit["audit"]] == ["pin_set"]  # nothing stored, nothing audited
    assert fe("calibrate", "--user", "ana", "--ceiling-ma", "12", "--simulated", "--pin-stdin",
              stdin=PIN + "\n", home=home).returncode == 5  # fmt: skip


def test_a_run_on_the_glove_asks_on_stderr_and_stops_at_the_end_of_input(home: Path) -> None:
    # No --simulated: the board simulator stands in for the glove; no answer after the PIN.
    r = fe("calibrate", "--user", "ana", "--ceiling-ma", "6", "--pin-stdin", stdin=PIN + "\n",
           home=home)  # fmt: skip
    assert r.returncode == 1 and r.stdout == ""
    assert r.stderr.splitlines() == [
        "Did you feel it? Yes or no.",
        "fingereye: calibration stopped",
    ]
    r = fe("calibrate", "--user", "ana", "--ceiling-ma", "6", "--bus", "97", "--pin-stdin",
           stdin=PIN + "\n", home=home)  # fmt: skip
    assert r.returncode != 0 and len(r.stderr.splitlines()) == 1, r.stderr
