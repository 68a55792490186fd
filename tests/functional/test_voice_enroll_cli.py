"""`fingereye voice enroll --user NAME --wav-dir DIR` and `fingereye voice --wav F --user NAME`."""

from __future__ import annotations

import os
import shutil
import sqlite3
from pathlib import Path

from tests.cli_helpers import fingereye
from tests.conftest import DATA

COMMANDS = DATA / "speech" / "commands"


def test_enroll_from_recordings_then_decode_with_the_enrolled_voice(tmp_path) -> None:  # type: ignore[no-untyped-def]
    assert fingereye("profiles", "create", "ada").code == 0
    # three takes of each word to enroll; the fourth is kept apart and decoded afterwards
    takes = tmp_path / "takes"
    for word in ("stop", "left", "right", "five"):
        files = sorted((COMMANDS / word).glob("*.wav"))
        (takes / word).mkdir(parents=True)
        for f in files[:3]:
            shutil.copy(f, takes / word / f.name)
    r = fingereye(
        "voice", "enroll", "--user", "ada", "--wav-dir", str(takes),
        "--phrases", "stop,left,right,five", "--no-speech", "--json",
    )  # fmt: skip
    assert r.code == 0, r.err
    doc = r.json()
    assert doc["takes"] == 12 and doc["user"] == "ada"
    assert doc["self_check"] == {"recognised": 12, "of": 12}
    assert doc["prompts"][0] == "Say stop. Take 1 of 3."
    assert doc["prompts"][-1].startswith("Voice enrolled: 12 takes; 12 of 12 recognised")
    db = Path(os.environ["FINGEREYE_HOME"]) / "data" / "fingereye.sqlite3"
    query = "SELECT phrase, COUNT(*) FROM voice_templates WHERE profile_name = ? GROUP BY phrase"
    rows = sqlite3.connect(db).execute(query, ("ada",)).fetchall()
    assert sorted(rows) == [("five", 3), ("left", 3), ("right", 3), ("stop", 3)]

    fourth = sorted((COMMANDS / "left").glob("*.wav"))[3]
    heard = fingereye("voice", "--wav", str(fourth), "--user", "ada", "--json")
    assert heard.code == 0, heard.err
    assert [(c["text"], c["command"]) for c in heard.json()["commands"]] == [("left", "navigate")]


def test_enroll_errors_are_one_line(tmp_path) -> None:  # type: ignore[no-untyped-def]
    r = fingereye("voice", "enroll", "--user", "nobody", "--wav-dir", str(tmp_path), "--no-speech")
    assert r.code == 5 and r.err.startswith("fingereye: ") and "Traceback" not in r.err
    assert fingereye("profiles", "create", "ada").code == 0
    bad = fingereye(
        "voice", "enroll", "--user", "ada", "--phrases", "banana", "--wav-dir", str(tmp_path)
    )
    assert bad.code == 2 and "banana" in bad.err
    missing = fingereye(
        "voice", "enroll", "--user", "ada", "--phrases", "stop", "--wav-dir", str(tmp_path),
        "--no-speech",
    )  # fmt: skip
    assert missing.code == 5 and "no recording for 'stop'" in missing.err
    plain = fingereye(
        "voice",
        "--wav",
        str(COMMANDS / "stop" / "audio_05-08-23-41-15-171d24pj_kx.wav"),
        "--user",
        "ada",
    )
    assert plain.code == 5 and "no enrolled voice" in plain.err
    assert fingereye("voice").code == 2
