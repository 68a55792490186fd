"""`--lang` as a user gives it: read, braille, follow; a missing pack and an unknown code."""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import pytest

from benchmarks import _wordscore_unicode as ws
from tests.cli_helpers import fingereye
from tests.conftest import DATA
from vision.ocr import find_tessdata
from vision.synth.text_page import print_page

PAGES = DATA / "ocr" / "languages"


@pytest.fixture(scope="module")
def french_page(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("fr") / "page.png"
    cv2.imwrite(str(path), print_page((PAGES / "fr.txt").read_text(encoding="utf-8"), "Latin"))
    return path


def test_read_in_french_brailles_with_the_french_table(french_page: Path) -> None:
    run = fingereye("read", str(french_page), "--lang", "fr", "--json")
    assert run.code == 0, run.err
    doc = run.json()
    assert doc["language"] == "fr" and doc["ocr_languages"] == "fra"
    assert doc["table"] == "fr-bfu-g2.ctb"
    assert ws.recall((PAGES / "fr.txt").read_text(encoding="utf-8"), doc["text"]) >= 0.95
    assert "être" in doc["text"] or "êtres" in doc["text"]


def test_a_missing_pack_is_one_line_and_reading_goes_on_in_english(
    french_page: Path, tmp_path: Path
) -> None:
    only_english = tmp_path / "tessdata"
    only_english.mkdir()
    os.symlink(find_tessdata() / "eng.traineddata", only_english / "eng.traineddata")
    run = fingereye(
        "read", str(french_page), "--lang", "fr", "--json",
        env={"TESSDATA_PREFIX": str(only_english)},
    )  # fmt: skip
    assert run.code == 0
    assert run.err.strip().splitlines() == [
        "No OCR data for French (tesseract-ocr-fra is not installed): reading as English."
    ]
    doc = run.json()
    assert doc["ocr_languages"] == "eng" and doc["table"] == "fr-bfu-g2.ctb"
    assert "Traceback" not in run.err


def test_an_unknown_language_is_a_usage_error_naming_the_known() -> None:
    run = fingereye("braille", "Haus", "--lang", "xx")
    assert run.code == 2
    assert run.err.strip().splitlines() == [
        "fingereye: unknown language 'xx'; known: en, de, fr, es, pt, nl, pl, cs, da, no, ru, hi"
        " (or auto)"
    ]


def test_braille_in_german_contracts_the_german_way() -> None:
    run = fingereye("braille", "und", "--lang", "de", "--json")
    assert run.code == 0, run.err
    assert run.json()["table"] == "de-g2.ctb"
    assert run.json()["braille"] == "⠥"  # Kurzschrift: "und" is one cell
    assert fingereye("braille", "und", "--json").json()["braille"] == "⠥⠝⠙"  # UEB spells it


def test_read_auto_detects_the_page_language(french_page: Path) -> None:
    run = fingereye("read", str(french_page), "--lang", "auto", "--json")
    assert run.code == 0, run.err
    assert run.json()["detected_language"] == "fr"
    assert run.json()["table"] == "fr-bfu-g2.ctb"
