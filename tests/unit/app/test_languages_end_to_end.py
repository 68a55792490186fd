"""Every language end to end: a printed page read, its lines in braille, its first line spoken.

The page is the language's known text (tests/data/ocr/languages/) printed through the
print-like path (render in a font of its script, blur, noise, JPEG); recall is measured with
the team's scorer after Unicode folding (benchmarks/_wordscore_unicode.py).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest

from app.braille import BrailleTranslator
from app.languages import ocr_languages
from benchmarks import _wordscore_unicode as ws
from profiles import languages
from tests.conftest import DATA
from vision.ocr import best_engine
from vision.read_page import read_page
from vision.synth.text_page import print_page

PAGES = DATA / "ocr" / "languages"
CODES = list(languages.LANGUAGES)


def truth_of(code: str) -> str:
    return (PAGES / f"{code}.txt").read_text(encoding="utf-8")


@lru_cache(maxsize=16)
def page_of(code: str) -> np.ndarray:
    return print_page(truth_of(code), languages.get(code).script)


@lru_cache(maxsize=16)
def read_text(code: str, tesseract: str) -> str:
    engine = best_engine(lang=tesseract)
    try:
        return read_page(page_of(code), engine).text
    finally:
        engine.close()


@pytest.mark.parametrize("code", CODES)
def test_a_clean_printed_page_reads_with_95_percent_recall(code: str) -> None:
    ocr = ocr_languages(code)
    assert ocr.notice is None and ocr.tesseract == languages.get(code).tesseract
    got = read_text(code, ocr.tesseract)
    assert ws.recall(truth_of(code), got) >= 0.95, got


@pytest.mark.parametrize("code", ["de", "fr", "pl", "cs", "ru", "hi"])
def test_the_language_model_reads_what_the_english_one_cannot(code: str) -> None:
    truth = truth_of(code)
    english = ws.recall(truth, read_text(code, "eng"))
    own = ws.recall(truth, read_text(code, languages.get(code).tesseract))
    assert own > english


@pytest.mark.parametrize("code", CODES)
def test_each_read_line_brailles_in_context_and_per_word(code: str) -> None:
    translator = BrailleTranslator(2, language=code)
    assert translator.table == languages.get(code).table_for(2)
    for line in read_text(code, languages.get(code).tesseract).splitlines():
        result = translator.translate(line)
        assert result.words and all(w.cells for w in result.words)
        assert tuple(c for w in result.words for c in w.cells) == tuple(
            c for c in result.cells if c
        )


def test_braille_differs_by_language() -> None:
    cells = {code: BrailleTranslator(2, language=code).translate("und").cells for code in CODES}
    assert cells["de"] != cells["en"]  # German Kurzschrift contracts "und" its own way


@pytest.mark.parametrize("code", CODES)
def test_each_voice_speaks_the_first_line(code: str) -> None:
    from drivers.speech.synth import Pyttsx3Synth

    if not Pyttsx3Synth.check():
        pytest.skip("espeak-ng is not installed")
    line = truth_of(code).replace("।", ".").split(".")[0]
    synth = Pyttsx3Synth(rate_wpm=175, voice=languages.get(code).voice)
    try:
        clip = synth.render(line)
    finally:
        synth.close()
    per_word = clip.duration_s / len(line.split())
    assert 0.15 <= per_word <= 1.2, per_word  # 175 wpm is 0.34 s a word
    assert np.abs(clip.samples.astype(np.int32)).max() > 1000  # sound, not silence


def test_missing_pack_falls_back_to_the_others_with_one_notice() -> None:
    ocr = ocr_languages("de+en", installed={"eng"})
    assert ocr.tesseract == "eng"
    assert ocr.notice == (
        "No OCR data for German (tesseract-ocr-deu is not installed): reading as English."
    )
    assert ocr.reader.code == "de"  # still brailled and spoken as German
    none = ocr_languages("ru", installed=set())
    assert none.tesseract == "eng" and "tesseract-ocr-rus" in (none.notice or "")
    both = ocr_languages("de+en", installed={"eng", "deu"})
    assert both.tesseract == "deu+eng" and both.notice is None


def test_two_languages_read_a_mixed_page() -> None:
    text = truth_of("de") + "\n" + truth_of("en")
    page = print_page(text, "Latin")
    engine = best_engine(lang=ocr_languages("de+en").tesseract)
    try:
        got = read_page(page, engine).text
    finally:
        engine.close()
    assert ws.recall(text, got) >= 0.95


@pytest.mark.parametrize("code", ["en", "de", "fr", "ru", "hi"])
def test_the_page_language_is_detected(code: str) -> None:
    from app.languages import detect_page_language

    assert detect_page_language(page_of(code)).code == code
