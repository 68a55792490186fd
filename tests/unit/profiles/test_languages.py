"""The language table: every row usable here, settings parsed, the profile keeps its language."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from profiles import languages
from profiles.errors import InvalidSetting
from profiles.model import Profile
from profiles.store import ProfileStore, Role
from tests.conftest import ROOT


def test_ten_languages_three_scripts_and_many_braille_codes() -> None:
    rows = languages.LANGUAGES.values()
    assert len(languages.LANGUAGES) >= 10
    assert {r.script for r in rows} >= {"Latin", "Cyrillic", "Devanagari"}
    assert len({r.braille_system for r in rows}) == len(languages.LANGUAGES)


@pytest.mark.parametrize("code", list(languages.LANGUAGES))
def test_each_row_has_its_tables_and_its_ocr_data_here(code: str) -> None:
    import louis

    from vision.ocr import installed_languages

    row = languages.get(code)
    for table in row.braille.values():
        louis.checkTable([table])  # RuntimeError if liblouis-data lacks it
    assert row.tesseract in installed_languages(), f"install {row.tesseract_package}"
    assert 1 in row.braille  # every language has an uncontracted table
    assert row.common_words and all(w == w.lower() for w in row.common_words)


def test_install_deps_knows_the_same_languages_and_packages() -> None:
    script = (ROOT / "packaging" / "install-deps.sh").read_text()
    pairs = dict(re.findall(r"\[([a-z]{2})\]=([a-z]{3})", script))
    assert pairs == {c: r.tesseract for c, r in languages.LANGUAGES.items()}
    conf = (ROOT / "packaging" / "languages.conf").read_text().split("\n")
    listed = {line.strip() for line in conf if line.strip() and not line.startswith("#")}
    assert listed == set(languages.LANGUAGES)


def test_settings_parse_and_name_the_known_codes() -> None:
    assert languages.normalise(" DE+en+de ") == "de+en"
    assert languages.tesseract_codes("de+en") == ("deu", "eng")
    assert languages.primary("fr+en").code == "fr"
    assert languages.primary("auto").code == "en"
    with pytest.raises(InvalidSetting, match=r"unknown language 'xx'; known: en, de"):
        languages.parse("de+xx")
    with pytest.raises(InvalidSetting):
        languages.parse("")


def test_voice_follows_the_language_unless_the_profile_speaks_it() -> None:
    assert languages.voice_for("de", "en-us") == "de"
    assert languages.voice_for("en", "en-us") == "en-us"
    assert languages.voice_for("de", "de+f3") == "de+f3"  # the reader's own German voice
    assert languages.voice_for("no", "en-us") == "nb"


def test_grade_the_language_lacks_falls_back_to_the_nearest() -> None:
    assert languages.get("nl").table_for(2) == "nl.tbl"
    assert languages.get("de").table_for(2) == "de-g2.ctb"


def test_text_language_guessed_by_script_then_common_words() -> None:
    guess = languages.guess_from_text
    assert guess("Der Hund und die Katze sind in dem Haus")
    assert guess("Der Hund und die Katze sind in dem Haus").code == "de"  # type: ignore[union-attr]
    assert guess("le chat et la souris dans une maison").code == "fr"  # type: ignore[union-attr]
    assert guess("Все люди рождаются свободными").code == "ru"  # type: ignore[union-attr]
    assert guess("सभी मनुष्यों को").code == "hi"  # type: ignore[union-attr]
    assert guess("12 34 !!") is None


def test_profile_holds_its_language_through_the_store(tmp_path: Path) -> None:
    with ProfileStore.open(tmp_path / "p.db") as store:
        store.create(Profile("Ana", language="DE+en"), Role.USER)
        assert store.get("Ana").language == "de+en"
        store.create(Profile("Bob"), Role.USER)
        assert store.get("Bob").language == "en"
    with pytest.raises(InvalidSetting, match="unknown language"):
        Profile("Cy", language="klingon")


def test_a_device_from_before_languages_reads_english(tmp_path: Path) -> None:
    from profiles.db import connect, migrate
    from profiles.store import COMPONENT, MIGRATIONS

    conn2 = connect(tmp_path / "v3.db")
    migrate(conn2, COMPONENT, MIGRATIONS[:3])
    conn2.execute(
        "INSERT INTO profiles (name, output_mode, braille_grade, braille_code, reading_speed_wpm,"
        " speech_voice, speech_rate_wpm, speech_volume, intensity_ma, phase_width_us,"
        " pulse_rate_hz, electrode_gains, perception_threshold_ma, comfort_max_ma,"
        " max_intensity_ma, max_session_minutes, created_at, updated_at) VALUES"
        " ('Legacy', 'braille', 2, 'ueb', 60, 'en-us', 175, 1.0, 1.5, 200, 50.0,"
        " '[1,1,1,1,1,1]', 1.0, 3.0, 4.0, 30, 0, 0)"
    )
    conn2.commit()
    with ProfileStore(conn2) as store:  # migrates to the schema with the language column
        assert store.get("Legacy").language == "en"


def test_install_deps_installs_the_packs_asked_for_and_refuses_unknown_codes() -> None:
    import subprocess

    script = str(ROOT / "packaging" / "install-deps.sh")

    def run(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(["bash", script, *args], capture_output=True, text=True, timeout=30)

    listed = run("--languages", "de,ru", "--list").stdout.split()
    assert {"tesseract-ocr-eng", "tesseract-ocr-deu", "tesseract-ocr-rus"} <= set(listed)
    assert "tesseract-ocr-fra" not in listed and "fonts-noto-core" in listed
    english_only = run("--languages", "en", "--list").stdout.split()
    assert not [
        p for p in english_only if p.startswith("tesseract-ocr-") and p != "tesseract-ocr-eng"
    ]
    every = set(run("--list").stdout.split())  # packaging/languages.conf: all of them
    assert {r.tesseract_package for r in languages.LANGUAGES.values()} <= every
    bad = run("--languages", "de,xx")
    assert bad.returncode == 2 and "unknown language 'xx'" in bad.stderr
