"""The app's own words: every marked message in the English template and translated in French."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from app import i18n

PLACEHOLDER = re.compile(r"\{[^{}]*\}")


@pytest.fixture(autouse=True)
def _english_after() -> object:
    yield
    i18n.use("en")


def test_the_template_holds_every_marked_message() -> None:
    marked = i18n.extract(i18n.source_files())
    assert marked, "no message is marked"
    assert i18n.TEMPLATE.read_text(encoding="utf-8") == i18n.template(marked), (
        "app/locale/messages.pot is stale: python -m app.i18n > app/locale/messages.pot"
    )


@pytest.mark.parametrize("language", [c for c in i18n.available() if c != "en"])
def test_each_catalogue_translates_every_message_and_keeps_placeholders(language: str) -> None:
    entries = i18n.load_po(i18n.LOCALE_DIR / f"{language}.po")
    marked = i18n.extract(i18n.source_files())
    untranslated = sorted(set(marked) - set(entries))
    assert not untranslated, f"{language}.po lacks {untranslated[:3]}"
    assert not set(entries) - set(marked) - {""}, "translations of messages no longer used"
    for msgid, msgstr in entries.items():
        assert sorted(PLACEHOLDER.findall(msgid)) == sorted(PLACEHOLDER.findall(msgstr)), msgid
        assert (msgstr.strip() and msgstr != msgid) or len(msgid) < 12, f"{msgid!r} not translated"


def test_french_is_complete() -> None:
    assert "fr" in i18n.available()


def test_use_switches_what_is_said_and_english_is_the_message_itself() -> None:
    msg = "Voice commands stay in English."
    assert i18n._(msg) == msg
    assert i18n.use("fr") is True
    assert i18n._(msg) == "Les commandes vocales restent en anglais."
    assert i18n.current_language() == "fr"
    assert i18n.use("hi") is False  # no Hindi catalogue: English, never an error
    assert i18n._(msg) == msg


def test_the_loader_reads_continuations_escapes_and_skips_fuzzy(tmp_path: Path) -> None:
    po = tmp_path / "xx.po"
    po.write_text(
        'msgid ""\nmsgstr "Language: xx\\n"\n\n'
        '#: app/a.py\nmsgid "two "\n"lines"\nmsgstr "deux "\n"lignes \\"ok\\""\n\n'
        '#, fuzzy\nmsgid "unsure"\nmsgstr "incertain"\n\n'
        'msgid "empty"\nmsgstr ""\n',
        encoding="utf-8",
    )
    assert i18n.load_po(po) == {"two lines": 'deux lignes "ok"'}


def test_a_broken_catalogue_names_its_line(tmp_path: Path) -> None:
    po = tmp_path / "xx.po"
    po.write_text('msgid "a"\nmsgstr b\n', encoding="utf-8")
    with pytest.raises(i18n.PoFormatError, match=r"xx.po:2"):
        i18n.load_po(po)


def test_a_missing_pack_notice_is_said_in_the_readers_language() -> None:
    from app.languages import ocr_languages

    i18n.use("fr")
    notice = ocr_languages("de", installed={"eng"}).notice
    assert notice == (
        "Pas de données de reconnaissance pour German (tesseract-ocr-deu n'est pas installé) :"
        " lecture en anglais."
    )


def test_the_reader_hears_the_apps_words_in_french() -> None:
    import dataclasses

    from app.reading.backend import EventKind, ReadingEvent, ReadingState, Tracking
    from app.reading.phrases import event_phrase, status_phrase
    from app.tui import keymap

    state = dataclasses.replace(
        ReadingState(), word_count=12, word_index=2, intensity_ma=2.5, limit_ma=4.0,
        speed_wpm=90, tracking=Tracking.FOLLOWING, word="chat",
    )  # fmt: skip
    english = status_phrase(state)
    assert english.startswith("following the line, word 'chat', word 3 of 12, line 1, mode braille")
    i18n.use("fr")
    assert status_phrase(state) == (
        "suit la ligne, mot 'chat', mot 3 sur 12, ligne 1, mode braille, intensité 2.5"
        " milliampères sur au plus 4 milliampères, vitesse 90 mots par minute, braille degré 2 UEB"
    )
    assert event_phrase(ReadingEvent(EventKind.LOADED, state)) == "page prête, 12 mots"
    help_said = keymap.spoken_help()
    assert help_said.startswith("Touches. F1: Aide : lister et dire toutes les touches.")
    assert help_said.endswith("Les commandes vocales restent en anglais.")
    i18n.use("en")
    assert status_phrase(state) == english
    assert "English" not in keymap.spoken_help()  # English help is unchanged
