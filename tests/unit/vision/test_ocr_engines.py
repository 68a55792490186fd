"""RapidOCR behind OcrEngine, `auto`, the plausibility gate and falling back between engines."""

from __future__ import annotations

import logging
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np
import pytest

from tests.conftest import SCANS
from vision.boxes import Word
from vision.errors import BadImage
from vision.image_io import load_image
from vision.ocr import best_engine
from vision.ocr.auto import AutoEngine
from vision.ocr.base import OcrEngine, OcrResult, PageSegMode
from vision.ocr.gate import gate_lines, looks_like_print
from vision.ocr.rapidocr_engine import RapidOcrEngine
from vision.read_page import read_page, read_page_with_fallback

OWN = Path(__file__).resolve().parents[2] / "data" / "ocr"
RECEIPT = OWN / "photos" / "docunet_4_2.png"


@pytest.fixture(scope="session")
def rapid() -> Iterator[RapidOcrEngine]:
    """RapidOCR loaded once for the whole session (its models take a few seconds)."""
    if not RapidOcrEngine.check():
        pytest.skip("rapidocr / onnxruntime or its bundled models are not installed")
    engine = RapidOcrEngine()
    yield engine
    engine.close()


@pytest.fixture(scope="session")
def tess() -> Iterator[OcrEngine]:
    engine = best_engine("tesseract")
    yield engine
    engine.close()


@pytest.fixture(scope="session")
def auto(tess: OcrEngine, rapid: RapidOcrEngine) -> AutoEngine:
    return AutoEngine(tess, rapid)


@pytest.fixture(scope="session")
def receipt() -> np.ndarray:
    return load_image(RECEIPT)


def test_rapidocr_reads_the_page_with_a_box_for_every_word(rapid: RapidOcrEngine) -> None:
    page = load_image(SCANS / "phototest.tif")
    result = rapid.recognize(page)
    text = " ".join(w.text for w in result.words)
    assert text.startswith("This is a lot of 12 point text to test the")
    h, w = page.shape[:2]
    first_line = [wd for wd in result.words if wd.line == 0]
    xs = [wd.box.x for wd in first_line]
    assert xs == sorted(xs) and len(set(xs)) == len(xs)  # words side by side, not one line box
    for word in result.words:
        assert word.box.x >= 0 and word.box.x2 <= w + 2 and word.box.y >= 0 and word.box.y2 <= h
        assert word.box.w < 0.5 * w and 0 <= word.conf <= 100
    # "point" sits where the page has it: its box holds ink
    point = next(wd for wd in first_line if wd.text == "point")
    crop = page[point.box.y : point.box.y2, point.box.x : point.box.x2]
    assert crop.min() < 100


def test_rapidocr_recognises_a_word_crop_without_detection(rapid: RapidOcrEngine) -> None:
    page = load_image(SCANS / "phototest.tif")
    words = rapid.recognize(page).words
    quick = next(w for w in words if w.text == "quick")
    b = quick.box
    text, conf = rapid.recognize_text(page[b.y - 4 : b.y2 + 4, b.x - 4 : b.x2 + 4])
    assert text == "quick" and conf > 80


def test_auto_reads_the_receipt_photo_tesseract_cannot(auto: AutoEngine, wordscore) -> None:  # type: ignore[no-untyped-def]
    truth = (OWN / "truth" / "docunet_4_2.txt").read_text()
    reading = read_page(load_image(RECEIPT), auto)
    assert wordscore.recall(truth, reading.text) >= 0.90
    assert "EMPIRE PAVILION" in reading.text and "$21.56" in reading.text


def test_the_table_under_the_receipt_gives_silence(
    auto: AutoEngine, tess: OcrEngine, receipt: np.ndarray
) -> None:
    # Above y=110 the photo holds the wooden table and the receipt's torn top edge, no print
    def on_the_table(words: list[Word]) -> list[str]:
        return [w.text for w in words if w.box.cy < 110]

    assert on_the_table(read_page(receipt, auto).words) == []
    # Tesseract alone reads the wood as syllables ("is a ace _ —"): the gate makes the silence
    assert len(on_the_table(read_page(receipt, tess).words)) >= 5


def test_a_page_with_no_print_gives_no_words(auto: AutoEngine) -> None:
    rng = np.random.default_rng(7)
    grain = (rng.normal(170, 25, (480, 640)).clip(0, 255)).astype(np.uint8)
    assert read_page(grain, auto).words == []
    blank = np.full((480, 640), 235, np.uint8)
    assert read_page(blank, auto).words == []


@pytest.mark.parametrize(
    ("text", "ok"),
    [
        ("EMPIRE", True), ("$21.56", True), ("09/23/2017", True), ("C02F4216EBD61653", True),
        ("#:", True), ("=", True), ("“There", True), ("igno-", True), ("l'Antiquité.", True),
        ("_", False), ("—", False), ("aBcDe", False), ("x,y", False), (",.'", False),
        # every Latin alphabet RapidOCR is offered for (Polish, Czech, French œ); not Chinese
        # (the other script of its model)
        ("rodzą", True), ("człowiek", True), ("čtvrtek", True), ("cœur", True), ("Größe", True),
        ("中文", False), ("一", False), ("rnnstk", False),
    ],
)  # fmt: skip
def test_what_looks_like_print(text: str, ok: bool) -> None:
    assert looks_like_print(text) is ok


def test_the_gate_drops_unsure_lines_and_keeps_sure_ones() -> None:
    from vision.boxes import Box

    def words(texts: list[str], conf: float, line: int) -> list[Word]:
        return [Word(t, Box(20 * i, 30 * line, 18, 20), conf, line) for i, t in enumerate(texts)]

    page = words(["is", "a", "ace", "_", "—", "ard"], 45, 0) + words(["SALE", "AMOUNT"], 97, 1)
    assert [w.text for w in gate_lines(page)] == ["SALE", "AMOUNT"]


class _Broken(OcrEngine):
    """An engine that fails on every page, as a model that cannot run would."""

    name = "rapidocr"

    @classmethod
    def check(cls) -> bool:
        return True

    def recognize(
        self, image: np.ndarray, psm: PageSegMode = PageSegMode.AUTO, dpi: int = 300
    ) -> OcrResult:
        raise RuntimeError("onnxruntime: bad model")


def test_a_failing_engine_falls_back_to_the_other_with_one_logged_line(
    tess: OcrEngine, caplog: pytest.LogCaptureFixture
) -> None:
    # small print, which auto gives to RapidOCR
    page = cv2.resize(load_image(SCANS / "phototest.tif"), (400, 300), interpolation=cv2.INTER_AREA)
    with caplog.at_level(logging.WARNING):
        reading, used = read_page_with_fallback(page, AutoEngine(tess, _Broken()))
    assert used == tess.name
    assert "point text" in reading.text
    warnings = [r for r in caplog.records if r.levelno >= logging.WARNING]
    assert len(warnings) == 1 and "failed on the page" in warnings[0].getMessage()


def test_a_bad_image_is_not_blamed_on_the_engine(auto: AutoEngine) -> None:
    with pytest.raises(BadImage):
        read_page_with_fallback(np.zeros((4, 4), np.uint8), auto)


def test_asking_for_a_missing_engine_gives_the_other(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    monkeypatch.setattr(RapidOcrEngine, "check", classmethod(lambda cls: False))
    with caplog.at_level(logging.WARNING):
        engine = best_engine("rapidocr")
    try:
        assert engine.name in ("tesserocr", "pytesseract")
    finally:
        engine.close()
    assert len([r for r in caplog.records if r.levelno >= logging.WARNING]) == 1
    auto = best_engine("auto")
    try:
        assert isinstance(auto, AutoEngine) and auto.rapid is None and auto.tesseract is not None
    finally:
        auto.close()


def test_words_run_together_are_split_with_their_share_of_the_box() -> None:
    from vision.boxes import Box
    from vision.ocr.gate import split_run_together

    words = [
        Word("mode.To", Box(100, 10, 70, 20), 98, 0),
        Word("McDonald", Box(180, 10, 80, 20), 97, 0),
    ]
    out = split_run_together(words)
    assert [w.text for w in out] == ["mode.", "To", "McDonald"]
    assert out[0].box.x == 100 and out[1].box.x == 150 and out[1].box.x2 == 170
