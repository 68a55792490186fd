from __future__ import annotations

import pytest

from profiles.errors import CeilingExceeded, InvalidSetting
from profiles.model import SETTINGS, Profile, describe, parse_value


def test_defaults_are_valid_and_under_their_ceilings() -> None:
    p = Profile(name="alice")
    assert p.intensity_ma <= p.comfort_max_ma <= p.max_intensity_ma
    assert p.perception_threshold_ma <= p.comfort_max_ma
    assert len(p.electrode_gains) == 6


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"output_mode": "smell"}, "output_mode must be one of braille, audio, both"),
        ({"braille_grade": 3}, "braille_grade must be one of 1, 2"),
        ({"braille_code": "nemeth"}, "braille_code must be one of ueb, ebae"),
        ({"reading_speed_wpm": 0}, "reading_speed_wpm 0 words per minute is outside 10-400"),
        ({"speech_volume": 1.5}, "speech_volume 1.5 is outside 0-1"),
        ({"phase_width_us": 5000}, "phase_width_us 5000 microseconds is outside 20-1000"),
        ({"pulse_rate_hz": float("nan")}, "pulse_rate_hz must be a finite number"),
        ({"braille_grade": 1.5}, "braille_grade must be a whole number"),
        ({"electrode_gains": (1.0,) * 5}, "electrode_gains needs 6 or 8 values"),
        ({"electrode_gains": (1.0,) * 5 + (1.2,)}, "electrode 6 gain 1.2 is outside 0-1"),
        ({"speech_voice": "en us; rm"}, "is not a voice name"),
        ({"intensity_ma": 3.5}, "intensity 3.5 mA is above the comfort maximum 3 mA"),
        ({"perception_threshold_ma": 3.5}, "perception threshold 3.5 mA is above the comfort"),
    ],
)
def test_out_of_range_settings_are_refused_with_a_clear_message(
    changes: dict[str, object], message: str
) -> None:
    with pytest.raises(InvalidSetting, match=message.replace("(", r"\(")):
        Profile(name="alice").replace(**changes)


def test_values_above_a_ceiling_raise_ceiling_exceeded() -> None:
    with pytest.raises(CeilingExceeded, match="above the clinician's maximum intensity 4 mA"):
        Profile(name="a", comfort_max_ma=5.0, intensity_ma=4.5)
    with pytest.raises(CeilingExceeded, match="comfort maximum 5 mA"):
        Profile(name="a", comfort_max_ma=5.0)


def test_hardware_limit_is_never_exceeded_even_by_a_clinician_profile() -> None:
    with pytest.raises(InvalidSetting, match="outside 0-10 milliamps"):
        Profile(name="a", max_intensity_ma=12.0)


def test_bad_names_and_unknown_settings() -> None:
    with pytest.raises(InvalidSetting, match="profile name"):
        Profile(name="")
    with pytest.raises(InvalidSetting, match="unknown setting 'volume'"):
        Profile(name="a").replace(volume=1)


def test_describe_speaks_units() -> None:
    assert describe("intensity_ma", 4.5) == "intensity 4.5 milliamps"
    assert describe("max_session_minutes", 30) == "maximum session 30 minutes"


def test_parse_value_from_typed_text() -> None:
    assert parse_value("intensity_ma", "2.5") == 2.5
    assert parse_value("electrode_gains", "1, 0.5,1 1 1 0.9") == (1, 0.5, 1, 1, 1, 0.9)
    with pytest.raises(InvalidSetting, match="must be a number"):
        parse_value("intensity_ma", "lots")
    with pytest.raises(InvalidSetting, match="whole number"):
        parse_value("braille_grade", "1.5")


def test_every_setting_has_a_spoken_label() -> None:
    assert all(s.label for s in SETTINGS.values())
