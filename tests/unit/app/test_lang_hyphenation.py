"""Words split across printed lines rejoined, and long words broken for a display, per language.

The words are real: the soft splits are words of each language's test page (Article 1 and 3 of
the UDHR, ``tests/data/ocr/languages/``) split where the language's patterns allow, the kept
hyphens are compounds written with one in that language.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from app.braille import BrailleTranslator
from app.hyphenation import (
    hyphen_cells,
    join_across_lines,
    language_words,
    layout_cells,
    legal_breaks,
    rejoin_lines,
)
from benchmarks.hyphenation import HARD, SOFT
from tests.conftest import DATA

PAGES = DATA / "ocr" / "languages"


@pytest.mark.parametrize(("lang", "first", "second", "word"), SOFT + HARD, ids=lambda v: str(v))
def test_a_word_split_across_lines_is_read_as_the_language_writes_it(
    lang: str, first: str, second: str, word: str
) -> None:
    assert join_across_lines(first, second, lang, (), language_words(lang)) == word


@pytest.mark.parametrize(("lang", "first", "second", "word"), SOFT, ids=lambda v: str(v))
def test_without_the_dictionary_the_patterns_still_rejoin_the_typesetters_splits(
    lang: str, first: str, second: str, word: str
) -> None:
    assert join_across_lines(first, second, lang) == word


def test_the_page_itself_decides_a_word_no_dictionary_has() -> None:
    # "Zig-lar": the patterns do not split there, but the page prints the name whole elsewhere
    assert join_across_lines("Zig-", "lar", "en", words=frozenset()) == "Zig-lar"
    assert join_across_lines("Zig-", "lar", "en", ["Ziglar,", "was"], frozenset()) == "Ziglar"


def test_numbers_dashes_and_punctuation_are_not_words_split() -> None:
    assert join_across_lines("COVID-", "19", "en") == "COVID-19"
    assert join_across_lines("-", "and", "en") is None  # a dash standing alone
    assert join_across_lines("word", "next", "en") is None  # no hyphen at all
    assert join_across_lines("bro\u00ad", "ther", "en") == "brother"  # a soft hyphen always goes


def test_rejoined_lines_give_the_word_to_the_first_line() -> None:
    lines = ["Alle Menschen sind frei und gleich an Wür-", "de und Rechten geboren. Baden-",
             "Württemberg", "liegt im Süden."]  # fmt: skip
    assert rejoin_lines(lines, "de") == [
        "Alle Menschen sind frei und gleich an Würde",
        "und Rechten geboren. Baden-Württemberg",
        "liegt im Süden.",
    ]


def test_the_real_scans_line_end_hyphens_are_rejoined() -> None:
    # the UNLV page's ground truth keeps its typesetter's 13 line-end splits
    truth = (DATA / "ocr" / "scans" / "8071_093.3B.txt").read_text(encoding="utf-8")
    joined = "\n".join(rejoin_lines(truth.splitlines(), "en"))
    for word in ("explain", "simply,", "moment,\"", "presence,", "traditional", "unconditional",
                 "clergymen,", "encouragement.", "Ziglar", "exasperated", "fitting", "looking",
                 "father,"):  # fmt: skip
        assert word in joined.split(), word
    assert not any(line.rstrip().endswith("-") for line in joined.splitlines())


LONG_WORDS = {
    "en": "brotherhood",
    "de": "Brüderlichkeit",
    "fr": "fraternité",
    "es": "fraternalmente",
    "pt": "fraternidade",
    "nl": "onschendbaarheid",
    "pl": "bezpieczeństwa",
    "cs": "důstojnosti",
    "da": "broderskabets",
    "no": "menneskerettigheter",
    "ru": "достоинстве",
    "hi": "स्वतन्त्रता",
}


@pytest.mark.parametrize("grade", [1, 2])
@pytest.mark.parametrize("lang", sorted(LONG_WORDS))
def test_a_long_word_is_broken_for_the_display_at_a_legal_point(lang: str, grade: int) -> None:
    word = LONG_WORDS[lang]
    assert word in (PAGES / f"{lang}.txt").read_text(encoding="utf-8")
    translation = BrailleTranslator(grade, language=lang).translate(word)
    cells = translation.words[0].cells
    width = 8
    rows = layout_cells(translation, width, lang)
    assert all(len(r.cells) <= width for r in rows)
    hyphen = hyphen_cells(lang)
    shown: list[int] = []
    for r in rows[:-1]:
        if r.text.endswith("-"):
            assert r.cells[-len(hyphen) :] == hyphen  # the language's braille hyphen
            shown.extend(r.cells[: -len(hyphen)])
        else:
            shown.extend(r.cells)  # cut at the width: no legal point fits
    shown.extend(rows[-1].cells)
    assert tuple(shown) == cells  # the in-context braille, cell for cell
    if len(cells) <= width:
        assert len(rows) == 1
        return
    assert len(rows) >= 2
    breaks = legal_breaks(word, lang)
    pos = 0
    for r in rows[:-1]:
        pos += len(r.text.rstrip("-"))
        if r.text.endswith("-"):
            assert pos in breaks, (r.text, breaks)
    if lang != "hi":  # Hindi has no hyphenation dictionary: cut at the width
        assert rows[0].text.endswith("-")


def test_german_compounds_break_at_their_syllables_on_a_12_cell_display() -> None:
    text = "Die Donaudampfschifffahrtsgesellschaft fährt"
    rows = layout_cells(BrailleTranslator(1, language="de").translate(text), 12, "de")
    # Vollschrift: "au", "ei", "sch" are one cell each; "Donaudampf-" would be 11 cells
    assert [r.text for r in rows] == [
        "Die",
        "Donaudampf-",
        "schifffahrts-",
        "gesellschaft",
        "fährt",
    ]
    assert all(len(r.cells) <= 12 for r in rows)


def test_words_that_fit_a_row_are_never_broken() -> None:
    text = (PAGES / "en.txt").read_text(encoding="utf-8").splitlines()[0]
    translation = BrailleTranslator(2, language="en").translate(text)
    rows = layout_cells(translation, 20, "en")
    assert len(rows) > 5 and all(len(r.cells) <= 20 for r in rows)
    assert " ".join(r.text for r in rows) == " ".join(text.split())
    assert all(not r.text.endswith("-") for r in rows)


def test_a_tesseract_word_list_is_unpacked_once_and_none_without_its_tools(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from vision.ocr import wordlist

    path = wordlist.wordlist_path("fra", tmp_path)
    assert path is not None and path.parent == tmp_path
    words = path.read_text(encoding="utf-8").split()
    assert "fraternité" in words and "grand-mère" in words
    assert wordlist.wordlist_path("fra", tmp_path) == path  # cached: not unpacked again
    assert wordlist.wordlist_path("xyz", tmp_path / "x") is None  # no such traineddata
    monkeypatch.setattr(wordlist.shutil, "which", lambda _name: None)
    assert wordlist.wordlist_path("deu", tmp_path / "y") is None  # the programs are missing


def test_an_unwritable_data_folder_leaves_the_patterns_to_decide(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from app import paths
    from vision.ocr import wordlist

    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    monkeypatch.setattr(paths, "data_dir", lambda: blocker / "data")
    monkeypatch.setattr(wordlist, "_read", {})
    assert language_words("de") is None
    assert rejoin_lines(["Die Men-", "schen"], "de") == ["Die Menschen"]
