from __future__ import annotations

import shutil
import subprocess

import pytest

from tests.cli_helpers import fingereye
from tests.conftest import DATA


def test_voice_wav_json_lists_the_commands() -> None:
    wav = DATA / "speech" / "commands" / "right" / "audio_05-09-12-48-25-278dxycnalt.wav"
    r = fingereye("voice", "--wav", str(wav), "--json")
    assert r.code == 0, r.err
    (cmd,) = r.json()["commands"]
    assert (cmd["text"], cmd["command"], cmd["args"]) == (
        "right",
        "navigate",
        {"direction": "right"},
    )
    assert 0 <= cmd["start_s"] < cmd["end_s"] <= 1.1


def test_voice_raw_file_and_plain_output() -> None:
    r = fingereye("voice", "--wav", str(DATA / "speech" / "goforward.raw"))
    assert r.code == 0 and "'go forward' → navigate" in r.out


def test_voice_bad_input_is_one_line(tmp_path) -> None:  # type: ignore[no-untyped-def]
    bad = tmp_path / "x.wav"
    bad.write_bytes(b"not a wav at all")
    r = fingereye("voice", "--wav", str(bad))
    assert r.code == 5 and r.err.startswith("fingereye: ") and "Traceback" not in r.err
    assert fingereye("voice", "--wav", str(tmp_path / "missing.wav")).code == 5


def test_voice_answers_only_when_asked_for(tmp_path) -> None:  # type: ignore[no-untyped-def]
    if shutil.which("espeak-ng") is None:
        pytest.skip("espeak-ng is not installed")
    wav = tmp_path / "yes.wav"
    subprocess.run(["espeak-ng", "-w", str(wav), "yes"], check=True, timeout=30)
    asked = fingereye("voice", "--wav", str(wav), "--answers", "--json")
    assert asked.code == 0, asked.err
    assert [(c["text"], c["command"], c["args"]) for c in asked.json()["commands"]] == [
        ("yes", "answer", {"yes": True})
    ]
    reading = fingereye("voice", "--wav", str(wav), "--json")
    assert reading.code == 0, reading.err
    assert all(c["command"] != "answer" for c in reading.json()["commands"])
