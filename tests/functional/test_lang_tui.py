"""The TUI and the plain mode in French: titles shown and spoken, labels, answers, help."""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Iterator

import pytest

from app import i18n
from app.tui.screens.help import HelpScreen
from app.tui.screens.profiles import ProfilesScreen
from app.tui.screens.reading import ReadingScreen
from tests.fakes.tui_fakes import make_rig, run_async, settle, until

SIZE = (100, 40)


@pytest.fixture
def french() -> Iterator[None]:
    # as the app is assembled for a profile whose language is fr (app/reading/assemble.py)
    assert i18n.use("fr")
    yield
    i18n.use("en")


@run_async
async def _reading_screen_in_french() -> None:
    rig = make_rig()
    async with rig.app.run_test(size=SIZE) as pilot:
        await until(lambda: rig.backend.state().loaded, pilot)
        await settle(rig.app, pilot)
        screen = rig.app.screen
        assert isinstance(screen, ReadingScreen)
        assert screen.title == "Lecture"  # the header a magnifier user sees
        assert rig.spoken[0] == (
            "écran Lecture. P lance et met en pause, F1 liste toutes les touches. "
            "Lire, bouton, touche P"
        )
        assert "page prête, 4 mots" in rig.spoken
        assert str(screen.query_one("#status").render()).startswith("État : ")
        await pilot.press("f6")  # where am I
        await settle(rig.app, pilot)
        assert rig.spoken[-1].startswith("écran Lecture. Lire, bouton, touche P. ")
        await pilot.press("f3")
        await settle(rig.app, pilot, 0.3)
        assert isinstance(rig.app.screen, ProfilesScreen)
        assert rig.app.screen.title == "Profils"
        assert any(
            s.startswith("Écran des profils. 2 profils sur cet appareil") for s in rig.spoken
        )
        await pilot.press("f1")
        await settle(rig.app, pilot, 0.3)
        assert isinstance(rig.app.screen, HelpScreen)
        assert rig.app.screen.title == "Aide"
        assert any(s.startswith("Écran d'aide. ") for s in rig.spoken)
        await pilot.press("z")  # no help line has a word starting with Z
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "aucune ligne de touche avec un mot commençant par Z"


def test_the_tui_in_french_shows_and_speaks_french(french: None) -> None:
    _reading_screen_in_french()


@run_async
async def _reading_screen_in_english() -> None:
    rig = make_rig()
    async with rig.app.run_test(size=SIZE) as pilot:
        await until(lambda: rig.backend.state().loaded, pilot)
        await settle(rig.app, pilot)
        assert rig.app.screen.title == "Reading"
        assert rig.spoken[0] == (
            "Reading screen. P starts and pauses, F1 lists every key. Play, button, key P"
        )


def test_english_stays_the_words_themselves() -> None:
    i18n.use("en")
    _reading_screen_in_english()


@pytest.mark.skipif(shutil.which("msgfmt") is None, reason="gettext's msgfmt is not installed")
def test_msgfmt_counts_no_untranslated_or_fuzzy_french_message() -> None:
    run = subprocess.run(
        ["msgfmt", "--statistics", "-o", "/dev/null", str(i18n.LOCALE_DIR / "fr.po")],
        capture_output=True, text=True, check=True, timeout=30,
    )  # fmt: skip
    stats = run.stderr.strip()
    assert "translated message" in stats
    assert "untranslated" not in stats and "fuzzy" not in stats, stats


def test_doctor_says_its_lines_in_french_and_its_json_stays_english() -> None:
    from tests.cli_helpers import fingereye

    run = fingereye("doctor", "--lang", "fr")
    lines = run.out.splitlines()
    assert any(
        line.startswith("ok       langues de lecture: complètes : en de fr")
        and line.endswith("; les commandes vocales restent en anglais")
        for line in lines
    ), lines
    assert lines[-1] in (
        "Prêt pour la démonstration.",
        "Pas prêt : installez ce qui manque ci-dessus.",
    )
    assert run.code == (0 if lines[-1].startswith("Prêt") else 3)
    english = fingereye("doctor", "--json").json()
    assert {c["name"] for c in english["checks"]} >= {"reading languages", "tesseract eng data"}
