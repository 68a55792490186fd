"""Two engines' readings merged word by word, and which languages RapidOCR is offered for."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from benchmarks import wordscore
from vision.boxes import Box, Word
from vision.image_io import load_image
from vision.ocr import best_engine
from vision.ocr.auto import AutoEngine
from vision.ocr.base import OcrEngine, OcrResult, PageSegMode
from vision.ocr.rapidocr_engine import REC_MODEL, RapidOcrEngine, _models_dir
from vision.ocr.select import RAPIDOCR_LANGS, rapidocr_reads
from vision.ocr.vote import DISPUTED_MIN_CONF, vote_line, vote_word
from vision.read_auto import reread_unsure_lines
from vision.read_page import read_page

OWN = Path(__file__).resolve().parents[2] / "data" / "ocr"
FRENCH = OWN / "photos-fr" / "dys9_HistoireGeo_IMG_20210329_122536.jpg"


def _line(*readings: tuple[str, float]) -> list[Word]:
    return [Word(t, Box(40 * i, 0, 30, 20), c, 3) for i, (t, c) in enumerate(readings)]


def test_words_both_engines_read_alike_are_kept_as_sure() -> None:
    out = vote_line(_line(("The", 62), ("cat", 71)), _line(("the", 88), ("cat.", 95)))
    assert [w.text for w in out] == ["the", "cat."]  # the surer engine's spelling
    assert all(w.conf >= 99 for w in out) and {w.line for w in out} == {3}


def test_a_word_the_engines_disagree_on_is_dropped_unless_one_is_sure() -> None:
    # "SAI E" against "SALE": neither sure, nothing spoken there; the agreed words stay
    out = vote_line(
        _line(("Total", 90), ("SAI", 70), ("due", 85)),
        _line(("Total", 97), ("SALE", 80), ("due", 91)),
    )
    assert [w.text for w in out] == ["Total", "due"]
    # one engine sure of its reading: it is kept
    out = vote_line(_line(("a", 80), ("scène", 95)), _line(("a", 95), ("soène", 70)))
    assert [w.text for w in out] == ["a", "scène"]


def test_a_word_only_one_engine_read_needs_confidence() -> None:
    first = _line(("read", 95), ("aloud", 96))
    second = [*_line(("read", 95), ("aloud", 96)), Word("ii", Box(90, 0, 10, 20), 60, 0)]
    assert [w.text for w in vote_line(first, second)] == ["read", "aloud"]
    second[-1] = Word("now", Box(90, 0, 30, 20), 93, 0)
    assert [w.text for w in vote_line(first, second)] == ["read", "aloud", "now"]
    assert vote_line([], []) == []
    assert [w.text for w in vote_line([], _line(("sure", 97), ("unsure", 40)))] == ["sure"]


def test_one_word_read_by_two_engines() -> None:
    w = Word("foor", Box(0, 0, 30, 20), 60, 1)
    assert vote_word(w, "foot", 97.0) == Word("foot", w.box, 97.0, 1)  # the other one is sure
    assert vote_word(w, "fool", 70.0) is None  # neither is: a gap, not a wrong word
    assert vote_word(w, "Foor.", 50.0) == Word("foor", w.box, 99.0, 1)  # they agree
    sure = Word("Smith", w.box, DISPUTED_MIN_CONF, 1)
    assert vote_word(sure, "Srnith", 80.0) == sure


def test_rapidocr_is_offered_for_latin_script_languages_only() -> None:
    assert rapidocr_reads("eng") and rapidocr_reads("fra") and rapidocr_reads("deu+eng")
    assert not rapidocr_reads("rus") and not rapidocr_reads("hin+eng")


# every letter a reader of each language meets, upper and lower case
ALPHABETS = {
    "eng": "",
    "fra": "àâæçéèêëîïôœùûüÿ«»",
    "deu": "äöüß",
    "spa": "áéíóúüñ¿",
    "por": "ãõâêôáéíóúçà",
    "ita": "àèéìíîòóùú",
    "nld": "ëïéèöü",
    "dan": "æøå",
    "nor": "æøå",
    "swe": "åäö",
    "pol": "ąćęłńóśźż",
    "ces": "áčďéěíňóřšťúůýž",
}


def test_the_bundled_recogniser_holds_every_letter_of_those_languages() -> None:
    if not RapidOcrEngine.check():
        pytest.skip("rapidocr / onnxruntime or its bundled models are not installed")
    import onnxruntime

    folder = _models_dir()
    assert folder is not None
    session = onnxruntime.InferenceSession(
        str(folder / REC_MODEL), providers=["CPUExecutionProvider"]
    )
    chars = set(session.get_modelmeta().custom_metadata_map["character"].split("\n"))
    assert set(ALPHABETS) == RAPIDOCR_LANGS
    for lang, letters in ALPHABETS.items():
        alphabet = set("abcdefghijklmnopqrstuvwxyz" + letters)
        alphabet |= {ch.upper() for ch in alphabet if ch.upper() != ch and len(ch.upper()) == 1}
        missing = alphabet - chars
        assert not missing, f"{lang}: {''.join(sorted(missing))}"


def test_auto_reads_a_french_photo_with_its_accents() -> None:
    if not RapidOcrEngine.check():
        pytest.skip("rapidocr / onnxruntime or its bundled models are not installed")
    engine = best_engine("auto", "fra")
    try:
        assert isinstance(engine, AutoEngine) and engine.rapid is not None
        image = load_image(FRENCH)
        # half size keeps the test quick; the benchmark reads the photo as taken
        image = cv2.resize(image, None, fx=0.5, fy=0.5, interpolation=cv2.INTER_AREA)
        reading = read_page(image, engine)
    finally:
        engine.close()
    truth = FRENCH.with_suffix(".txt").read_text(encoding="utf-8")
    assert wordscore.recall(truth, reading.text) >= 0.9  # 81.6 as taken, before (docs/ocr.md)
    assert "théâtre" in reading.text.lower() or "scène" in reading.text.lower()
    assert np.isfinite([w.conf for w in reading.words]).all()


class _SecondEngine(OcrEngine):
    """RapidOCR's part in a line re-read: one fixed reading per crop, each crop recorded."""

    name = "rapidocr"

    def __init__(self, reading: list[tuple[str, float]]) -> None:
        self.reading = reading
        self.crops: list[np.ndarray] = []

    @classmethod
    def check(cls) -> bool:
        return True

    def recognize(
        self, image: np.ndarray, psm: PageSegMode = PageSegMode.AUTO, dpi: int = 300
    ) -> OcrResult:
        assert psm is PageSegMode.SINGLE_LINE  # recognition only, no detection
        self.crops.append(image)
        width = image.shape[1] // max(len(self.reading), 1)
        return OcrResult(
            [
                Word(t, Box(i * width, 0, width, image.shape[0]), c, 0)
                for i, (t, c) in enumerate(self.reading)
            ]
        )


def test_only_unsure_lines_are_read_again_and_merged_word_by_word() -> None:
    gray = np.full((200, 400), 255, np.uint8)
    sure = [Word("Chapter", Box(10, 10, 80, 20), 96, 0), Word("one", Box(100, 10, 40, 20), 95, 0)]
    unsure = [
        Word("The", Box(10, 60, 40, 20), 91, 1),
        Word("foor", Box(60, 60, 50, 20), 58, 1),  # misread, and Tesseract knows it is unsure
        Word("is", Box(120, 60, 20, 20), 93, 1),
    ]
    second = _SecondEngine([("The", 97), ("fool", 75), ("is", 96)])
    out = reread_unsure_lines(gray, sure + unsure, second)
    assert len(second.crops) == 1  # the sure line was not read again
    assert [w.text for w in out] == ["Chapter", "one", "The", "is"]  # no guess spoken
    second = _SecondEngine([("The", 97), ("foot", 96), ("is", 96)])
    out = reread_unsure_lines(gray, sure + unsure, second)
    assert [w.text for w in out] == ["Chapter", "one", "The", "foot", "is"]
    assert [w.line for w in out] == [0, 0, 1, 1, 1]
