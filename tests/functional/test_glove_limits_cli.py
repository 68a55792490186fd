"""Every way found round the clinician's ceiling (issue 13), tried through the real CLI.

Each test runs `fingereye` as a user would and checks what flowed (the simulated board's own
trace, the session log's per-electrode peaks) or what was refused, never the app's bookkeeping.
"""

from __future__ import annotations

import json
import sqlite3
import subprocess
import sys
from pathlib import Path

from app.sessions.access import ClinicianAccess
from app.sessions.limits import UsageLimits, save_limits
from app.sessions.schema import open_database
from profiles.store import ProfileStore, Role
from tests.cli_helpers import Run, fingereye

PIN = "739146"


def fe_stdin(*args: str, stdin: str) -> Run:
    proc = subprocess.run(
        [sys.executable, "-m", "app", *args],
        capture_output=True, text=True, timeout=120, input=stdin,
    )  # fmt: skip
    return Run(proc.returncode, proc.stdout, proc.stderr)


def db(home: Path) -> Path:
    return home / "data" / "fingereye.sqlite3"


def clinician_profile(home: Path, name: str, ceiling_ma: float) -> None:
    """A profile whose ceiling a clinician set (in-process, as the TUI's clinician screen)."""
    with ProfileStore.open(db(home)) as store:
        profile = store.new_profile(name).replace(
            max_intensity_ma=ceiling_ma,
            comfort_max_ma=ceiling_ma,
            intensity_ma=ceiling_ma,
            perception_threshold_ma=ceiling_ma / 2,
        )
        store.create(profile, Role.CLINICIAN)


def set_pin(home: Path) -> None:
    conn = open_database(db(home))
    ClinicianAccess(conn).set_pin(PIN)
    conn.close()


def peaks_logged(home: Path, user: str) -> dict[int, float]:
    conn = sqlite3.connect(db(home))
    rows = conn.execute(
        "SELECT e.electrode, MAX(e.max_current_ma) FROM electrode_samples e"
        " JOIN sessions s ON s.id = e.session_id WHERE s.user = ? GROUP BY e.electrode",
        (user,),
    ).fetchall()
    conn.close()
    return {int(e): float(ma) for e, ma in rows}


def test_stimulate_without_a_profile_stays_under_the_device_ceiling(fe_home: Path) -> None:
    # The run: 8.85 mA on the trace. Now the device's default ceiling (4 mA) holds.
    run = fingereye(
        "glove", "stimulate", "--sim", "--text", "go go go", "--intensity", "10",
        "--ceiling", "10", "--wpm", "120", "--json",
    )  # fmt: skip
    assert run.code == 0, run.err
    doc = run.json()
    assert doc["intensity"]["used_ma"] <= 4.0 and doc["intensity"]["limit_ma"] <= 4.0
    assert 3.5 <= doc["trace"]["max_abs_current_ma"] <= 4.0 + 1e-6


def test_only_a_clinician_moves_the_device_ceiling(fe_home: Path) -> None:
    set_pin(fe_home)
    refused = fe_stdin("profiles", "device-ceiling", "9", "--pin-stdin", stdin="000000\n")
    assert refused.code == 2 and refused.err.strip() == "fingereye: wrong clinician PIN"
    no_pin = fingereye("profiles", "device-ceiling", "9")
    assert no_pin.code == 2 and len(no_pin.err.strip().splitlines()) == 1
    assert fingereye("profiles", "device-ceiling", "--json").json() == {"device_ceiling_ma": 4.0}
    lowered = fe_stdin("profiles", "device-ceiling", "1.5", "--pin-stdin", stdin=PIN + "\n")
    assert lowered.code == 0, lowered.err
    run = fingereye(
        "glove", "stimulate", "--sim", "--text", "go", "--intensity", "10", "--ceiling", "10",
        "--wpm", "60", "--json",
    )  # fmt: skip
    assert run.code == 0, run.err
    assert run.json()["trace"]["max_abs_current_ma"] <= 1.5 + 1e-6
    # and a new profile starts at the device's clinician default, which a user cannot pass
    made = fingereye("profiles", "create", "bob", "--json")
    assert made.code == 0 and made.json()["created"]["max_intensity_ma"] == 1.5
    over = fingereye("profiles", "create", "eve", "intensity_ma=4", "comfort_max_ma=4")
    assert over.code == 5 and len(over.err.strip().splitlines()) == 1


def test_headless_demo_under_a_user_stays_under_their_ceiling(fe_home: Path) -> None:
    # The run: lim's ceiling 1.0 mA, 2.0 mA logged under lim.
    clinician_profile(fe_home, "lim", 1.0)
    assert fingereye("profiles", "create", "ana", "intensity_ma=3", "comfort_max_ma=3").code == 0
    for extra in ((), ("--profile", "ana")):  # lim wearing the glove with ana's settings too
        run = fingereye(
            "demo", "--headless", "--seconds", "4", "--wpm", "120", "--no-speech", "--json",
            "--user", "lim", *extra, timeout=90,
        )  # fmt: skip
        assert run.code == 0, run.err
    peaks = peaks_logged(fe_home, "lim")
    assert peaks, "the demo's sessions must log what flowed"
    assert max(peaks.values()) <= 1.0 + 0.005, peaks


def test_deleting_a_profile_with_clinician_settings_needs_the_pin(fe_home: Path) -> None:
    # The run: delete ana, create her again at 4 mA: the ceiling was back at 4.0 mA.
    set_pin(fe_home)
    clinician_profile(fe_home, "ana", 2.0)
    refused = fingereye("profiles", "delete", "ana", "--yes")
    assert refused.code == 2 and len(refused.err.strip().splitlines()) == 1
    wrong = fe_stdin("profiles", "delete", "ana", "--yes", "--pin-stdin", stdin="111111\n")
    assert wrong.code == 2
    again = fingereye("profiles", "create", "ana", "intensity_ma=4", "comfort_max_ma=4")
    assert again.code == 5  # she still exists, with her ceiling
    shown = fingereye("profiles", "show", "ana", "--json").json()["profile"]
    assert shown["max_intensity_ma"] == 2.0
    run = fingereye(
        "glove", "stimulate", "--sim", "--profile", "ana", "--text", "go", "--intensity", "4",
        "--wpm", "60", "--json",
    )  # fmt: skip
    assert run.code == 0, run.err
    assert run.json()["trace"]["max_abs_current_ma"] <= 2.0 + 1e-6
    # With the PIN the clinician may delete her; a profile nobody changed needs none.
    ok = fe_stdin("profiles", "delete", "ana", "--yes", "--pin-stdin", stdin=PIN + "\n")
    assert ok.code == 0, ok.err
    assert fingereye("profiles", "create", "tmp").code == 0
    assert fingereye("profiles", "delete", "tmp", "--yes").code == 0


def test_headless_demo_holds_the_prolonged_use_limit(fe_home: Path, tmp_path: Path) -> None:
    # The run: limits of a minute, 80 s of stimulation with no warning, no limit event.
    clinician_profile(fe_home, "lim", 2.0)
    conn = open_database(db(fe_home))
    save_limits(conn, "lim", UsageLimits(5.0, None, (3.0,)), ClinicianAccess(conn))
    conn.close()
    spoken = tmp_path / "speech.jsonl"
    run = fingereye(
        "demo", "--headless", "--seconds", "30", "--wpm", "120", "--json", "--user", "lim",
        "--speech-log", str(spoken), timeout=120,
    )  # fmt: skip
    assert run.code == 0, run.err
    assert run.json()["limit_reached"] is True
    entries = [json.loads(line) for line in spoken.read_text().splitlines()]
    said = [e["text"] for e in entries if "text" in e]  # a cut is logged as {"stop": true}
    assert any(s.startswith("Reading time: ") and "left this session" in s for s in said), said
    assert "Session time limit reached. Stimulation is stopping now." in said
    conn = sqlite3.connect(db(fe_home))
    kinds = [k for (k,) in conn.execute("SELECT kind FROM session_events ORDER BY t_unix_s")]
    started, ended = conn.execute("SELECT started_unix_s, ended_unix_s FROM sessions").fetchone()
    conn.close()
    assert "limit_warning" in kinds and "limit_reached" in kinds
    assert ended - started < 20, "the demo must end at the limit, not run its 30 s"
