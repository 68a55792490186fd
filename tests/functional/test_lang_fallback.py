"""`read` keeps the reader's language when its engine fails, and reads a profile's language."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import cv2
import pytest

from benchmarks import _wordscore_unicode as ws
from tests.cli_helpers import fingereye
from tests.conftest import DATA
from vision.ocr import find_tessdata
from vision.synth.text_page import print_page

PAGES = DATA / "ocr" / "languages"
FRENCH = (PAGES / "fr.txt").read_text(encoding="utf-8")

# The real CLI in a real process, with tesserocr crashing on every page (as OCRmyPDF's test
# plugins simulate an engine's failure).
CRASHING_TESSEROCR = """
import sys
from vision.ocr.tesserocr_engine import TesserocrEngine

def crash(self, *args, **kwargs):
    raise RuntimeError("simulated Tesseract crash")

TesserocrEngine.recognize = crash
from app.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.fixture(scope="module")
def french_page(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("fr") / "page.png"
    cv2.imwrite(str(path), print_page(FRENCH, "Latin"))
    return path


def test_when_the_engine_fails_the_fallback_still_reads_french(french_page: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-c", CRASHING_TESSEROCR, "read", str(french_page), "--lang", "fr",
         "--engine", "tesserocr", "--json"],
        capture_output=True, text=True, timeout=180, stdin=subprocess.DEVNULL,
        env=dict(os.environ), cwd=Path(__file__).resolve().parents[2],
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    # RapidOCR's recogniser spells French (vision/ocr/select.RAPIDOCR_LANGS), else Tesseract
    # run the other way: either reads the page in French
    assert doc["engine"] in ("rapidocr", "pytesseract")
    assert doc["ocr_languages"] == "fra" and doc["table"] == "fr-bfu-g2.ctb"
    assert ws.recall(FRENCH, doc["text"]) >= 0.95
    assert "égaux" in doc["text"] and "fraternité" in doc["text"]  # French diacritics kept


@pytest.mark.parametrize(
    ("lang", "fallback"),
    [
        ("fra", "rapidocr"),  # its recogniser has every French letter
        ("rus", "pytesseract"),  # it has no Cyrillic: Tesseract the other way, in Russian
    ],
)
def test_the_fallback_of_an_engine_reads_the_same_language(
    monkeypatch: pytest.MonkeyPatch, lang: str, fallback: str
) -> None:
    from vision.ocr.rapidocr_engine import RapidOcrEngine
    from vision.ocr.tesserocr_engine import TesserocrEngine
    from vision.read_page import _other_engine

    if not (find_tessdata() / f"{lang}.traineddata").exists():
        pytest.skip(f"no {lang}.traineddata here")
    monkeypatch.setattr(RapidOcrEngine, "check", classmethod(lambda cls: True))
    engine = TesserocrEngine(lang=lang)
    try:
        other, opened = _other_engine(engine)
        assert other is not None and opened
        try:
            assert other.name == fallback and other.lang == lang
        finally:
            other.close()
    finally:
        engine.close()


def test_read_with_a_profile_reads_its_language_and_falls_back_to_its_other(
    french_page: Path, tmp_path: Path
) -> None:
    made = fingereye("profiles", "create", "ana", "language=de+fr")
    assert made.code == 0, made.err
    no_german = tmp_path / "tessdata"
    no_german.mkdir()
    for code in ("eng", "fra"):
        os.symlink(find_tessdata() / f"{code}.traineddata", no_german / f"{code}.traineddata")
    run = fingereye(
        "read", str(french_page), "--profile", "ana", "--json",
        env={"TESSDATA_PREFIX": str(no_german)},
    )  # fmt: skip
    assert run.code == 0, run.err
    assert run.err.strip().splitlines() == [
        "No OCR data for German (tesseract-ocr-deu is not installed): reading as French."
    ]
    doc = run.json()
    assert doc["language"] == "de" and doc["ocr_languages"] == "fra"
    assert doc["table"] == "de-g2.ctb"  # braille stays the reader's (German)
    assert ws.recall(FRENCH, doc["text"]) >= 0.95
