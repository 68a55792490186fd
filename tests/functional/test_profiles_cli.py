from __future__ import annotations

import sqlite3
from pathlib import Path

from tests.cli_helpers import fingereye


def test_create_set_show_list_as_a_user_would(fe_home: Path) -> None:
    assert fingereye("profiles", "create", "alice", "output_mode=both").code == 0
    assert fingereye("profiles", "create", "bob").code == 0
    r = fingereye("profiles", "set", "alice", "intensity_ma=2.5")
    assert r.code == 0 and "intensity 2.5 milliamps" in r.out
    listed = fingereye("profiles", "list", "--json").json()
    assert [p["name"] for p in listed["profiles"]] == ["alice", "bob"]
    assert listed["active"] == "alice"
    shown = fingereye("profiles", "show", "alice", "--json").json()["profile"]
    assert shown["intensity_ma"] == 2.5 and shown["output_mode"] == "both"
    # the row is in the database under FINGEREYE_HOME
    conn = sqlite3.connect(fe_home / "data" / "fingereye.sqlite3")
    assert conn.execute("SELECT intensity_ma FROM profiles WHERE name='alice'").fetchone() == (2.5,)


def test_ceilings_are_refused_with_one_line_and_exit_5(fe_home: Path) -> None:
    fingereye("profiles", "create", "alice")
    r = fingereye("profiles", "set", "alice", "max_intensity_ma=9")
    assert r.code == 5
    assert r.err.strip() == (
        "fingereye: max_intensity_ma is a clinician ceiling; only a clinician may change it"
    )
    assert "Traceback" not in r.err
    r = fingereye("profiles", "set", "alice", "comfort_max_ma=6")
    assert r.code == 5 and "above the clinician's maximum intensity" in r.err
    assert fingereye("profiles", "show", "alice", "--json").json()["profile"]["comfort_max_ma"] == 3


def test_bad_input_and_usage(fe_home: Path) -> None:
    assert fingereye("profiles", "show", "nobody").code == 5
    r = fingereye("profiles", "create", "x", "intensity_ma")
    assert r.code == 2 and "SETTING=VALUE" in r.err
    fingereye("profiles", "create", "x")
    r = fingereye("profiles", "delete", "x")
    assert r.code == 2 and "--yes" in r.err
    assert fingereye("profiles", "delete", "x", "--yes", "--json").json() == {"deleted": "x"}


def test_export_import_round_trip_and_home_option(tmp_path: Path) -> None:
    home = tmp_path / "h"
    fingereye("--home", str(home), "profiles", "create", "alice", "braille_grade=1")
    out = tmp_path / "alice.toml"
    assert fingereye("--home", str(home), "profiles", "export", "alice", str(out)).code == 0
    assert (home / "data" / "fingereye.sqlite3").exists()
    other = tmp_path / "h2"
    r = fingereye("--home", str(other), "profiles", "import", str(out), "--json")
    assert r.code == 0 and r.json()["imported"]["braille_grade"] == 1
    r = fingereye("--home", str(other), "profiles", "import", str(out))
    assert r.code == 5 and "--replace" in r.err
    # a user cannot smuggle a raised ceiling in through a file
    out.write_text(out.read_text().replace("max_intensity_ma = 4.0", "max_intensity_ma = 9.0"))
    r = fingereye("--home", str(other), "profiles", "import", str(out), "--replace")
    assert r.code == 5 and "clinician" in r.err
