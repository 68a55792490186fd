"""`read` on a page printed with line-end hyphens: the words brailled and spoken whole."""

from __future__ import annotations

from pathlib import Path

import cv2
import pytest

from app.braille import BrailleTranslator
from benchmarks.hyphenation import _split_words, typeset
from tests.cli_helpers import fingereye
from tests.conftest import DATA
from vision.synth.text_page import print_page

PAGES = DATA / "ocr" / "languages"


@pytest.fixture(scope="module")
def german_page(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[str]]:
    lines = typeset((PAGES / "de.txt").read_text(encoding="utf-8"), "de")
    path = tmp_path_factory.mktemp("de") / "page.png"
    cv2.imwrite(str(path), print_page("\n".join(lines), "Latin"))
    return path, lines


def test_a_german_page_split_by_the_typesetter_is_read_whole(
    german_page: tuple[Path, list[str]],
) -> None:
    path, lines = german_page
    splits = _split_words(lines)
    assert len(splits) >= 3  # "ge-" / "boren.", "ein-" / "ander", "begeg-" / "nen." ...
    run = fingereye("read", str(path), "--lang", "de", "--json")
    assert run.code == 0, run.err
    doc = run.json()
    as_printed = doc["text"].split()
    whole = doc["reading_text"].split()
    translator = BrailleTranslator(2, language="de")
    for first, _second, word in splits:
        assert first in as_printed  # the page as printed, as OCR read it
        assert word in whole and first not in whole
        # the braille of the line holds the word's own braille, not its two halves
        cells = translator.translate(word).unicode
        assert any(cells in line for line in doc["braille"].splitlines()), word
    assert len(doc["braille"].splitlines()) == len(doc["reading_text"].splitlines())


def test_braille_cells_breaks_a_long_word_for_a_small_display() -> None:
    run = fingereye(
        "braille", "Jeder hat das Recht auf menneskerettigheter", "--lang", "no", "--cells", "12",
        "--json",
    )  # fmt: skip
    assert run.code == 0, run.err
    rows = run.json()["rows"]
    assert all(len(r["braille"]) <= 12 for r in rows)
    broken = [r["text"] for r in rows if r["text"].endswith("-")]
    assert broken and all(b.startswith(("men", "neske", "ret", "tig")) for b in broken), rows
    assert "".join(r["text"].rstrip("-") for r in rows[-len(broken) - 1 :]).endswith("heter")
    bad = fingereye("braille", "word", "--cells", "2")
    assert bad.code == 5 and bad.err.strip() == "fingereye: --cells 2 is outside 4-200"
