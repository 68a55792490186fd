"""Choosing an OCR engine: a priority list plus each engine's side-effect-free check()."""

from __future__ import annotations

import logging

from vision.errors import MissingOcrEngine
from vision.ocr.base import OcrEngine
from vision.ocr.pytesseract_engine import PytesseractEngine
from vision.ocr.rapidocr_engine import RapidOcrEngine
from vision.ocr.tesserocr_engine import TesserocrEngine

log = logging.getLogger(__name__)

TESSERACT_PRIORITY: tuple[type[OcrEngine], ...] = (TesserocrEngine, PytesseractEngine)
PRIORITY: tuple[type[OcrEngine], ...] = (*TESSERACT_PRIORITY, RapidOcrEngine)
# What a user or a profile may ask for; "tesserocr" and "pytesseract" pick one way of running
# Tesseract, "tesseract" the best one here.
ENGINE_CHOICES = ("auto", "tesseract", "rapidocr", "tesserocr", "pytesseract")
DEFAULT_ENGINE = "auto"


def available_engines() -> list[type[OcrEngine]]:
    return [cls for cls in PRIORITY if cls.check()]


def open_engine(classes: tuple[type[OcrEngine], ...]) -> OcrEngine | None:
    """The first of ``classes`` that is there and loads; a load failure is logged once."""
    for cls in classes:
        if not cls.check():
            continue
        try:
            return cls()
        except MissingOcrEngine as exc:
            log.warning("OCR engine %s could not start: %s", cls.name, exc)
    return None


def best_engine(name: str | None = None) -> OcrEngine:
    """The engine asked for (see ENGINE_CHOICES; None means auto), or the other if it is
    missing or fails to load (one logged line); MissingOcrEngine when none works."""
    from vision.ocr.auto import AutoEngine, LazyEngine

    wanted = name or DEFAULT_ENGINE
    if wanted not in ENGINE_CHOICES:
        raise MissingOcrEngine(
            f"unknown OCR engine {wanted!r}: use one of {', '.join(ENGINE_CHOICES)}"
        )
    if wanted == "auto":
        tess = open_engine(TESSERACT_PRIORITY)
        # RapidOCR is loaded when a page first needs it
        rapid = LazyEngine(RapidOcrEngine) if RapidOcrEngine.check() else None
        if tess is None and rapid is None:
            raise MissingOcrEngine(
                "no OCR engine is available: install tesseract-ocr and tesseract-ocr-eng"
            )
        if tess is None or rapid is None:
            only = tess or rapid
            assert only is not None
            log.warning("OCR: only %s is available; auto reads with it alone", only.name)
        return AutoEngine(tess, rapid)
    by_name: dict[str, tuple[type[OcrEngine], ...]] = {
        "tesseract": TESSERACT_PRIORITY,
        "rapidocr": (RapidOcrEngine,),
    }
    first = by_name.get(wanted) or tuple(c for c in PRIORITY if c.name == wanted)
    engine = open_engine(first)
    if engine is not None:
        return engine
    fallback = TESSERACT_PRIORITY if wanted == "rapidocr" else (RapidOcrEngine,)
    if wanted in ("tesserocr", "pytesseract"):
        fallback = (*(c for c in TESSERACT_PRIORITY if c.name != wanted), RapidOcrEngine)
    engine = open_engine(fallback)
    if engine is None:
        raise MissingOcrEngine(
            f"OCR engine {wanted!r} is not available, nor any other: install tesseract-ocr "
            "and tesseract-ocr-eng"
        )
    log.warning("OCR engine %s is not available; reading with %s", wanted, engine.name)
    return engine
