from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from profiles import toml_io
from profiles.errors import BadProfileFile, InvalidSetting
from profiles.model import Profile


def test_round_trip_keeps_every_setting(tmp_path: Path) -> None:
    p = Profile(
        name="Dr. Lee-Smith 2",
        output_mode="both",
        braille_grade=1,
        braille_code="ebae",
        speech_voice="en+m3",
        electrode_gains=(1.0, 0.5, 0.25, 1.0, 0.75, 0.1, 0.2, 0.3),
        intensity_ma=1.25,
    )
    path = tmp_path / "p.toml"
    toml_io.write(p, path)
    doc = tomllib.loads(path.read_text())
    assert doc["ceilings"] == {"max_intensity_ma": 4.0, "max_session_minutes": 30}
    assert "max_intensity_ma" not in doc["profile"]
    assert toml_io.read(path) == p


def test_bad_files_give_one_clear_error(tmp_path: Path) -> None:
    with pytest.raises(BadProfileFile, match="not valid TOML"):
        toml_io.loads("[profile\nname=")
    with pytest.raises(BadProfileFile, match=r"no \[profile\] table"):
        toml_io.loads("format = 1\n")
    with pytest.raises(BadProfileFile, match=r"belongs under \[ceilings\]"):
        toml_io.loads('[profile]\nname = "a"\nmax_intensity_ma = 9.0\n')
    with pytest.raises(InvalidSetting, match="unknown setting 'colour'"):
        toml_io.loads('[profile]\nname = "a"\ncolour = "red"\n')
    with pytest.raises(InvalidSetting, match="braille_grade must be one of 1, 2"):
        toml_io.loads('[profile]\nname = "a"\nbraille_grade = 7\n')
    with pytest.raises(BadProfileFile, match="no such profile file"):
        toml_io.read(tmp_path / "missing.toml")
