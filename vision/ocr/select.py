"""Choosing an OCR engine: a priority list plus each engine's side-effect-free check()."""

from __future__ import annotations

import logging

from vision.errors import MissingOcrEngine
from vision.ocr.base import DEFAULT_LANG, OcrEngine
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


def open_engine(classes: tuple[type[OcrEngine], ...], lang: str = DEFAULT_LANG) -> OcrEngine | None:
    """The first of ``classes`` that is there and loads; a load failure is logged once.

    Tesseract's engines read ``lang``; RapidOCR's bundled model reads Latin script (its
    character list holds every letter of the languages in RAPIDOCR_LANGS) and Chinese, so it is
    offered only for those.
    """
    for cls in classes:
        if not cls.check():
            continue
        if cls is RapidOcrEngine and not rapidocr_reads(lang):
            continue
        try:
            return cls(lang=lang)  # type: ignore[call-arg]
        except MissingOcrEngine as exc:
            log.warning("OCR engine %s could not start: %s", cls.name, exc)
    return None


# Tesseract's names of the languages whose every letter is in the character list of RapidOCR's
# bundled recogniser (PP-OCRv6 small; checked against the model by test_select.py). Measured on
# the French worksheet photos (docs/ocr.md): RapidOCR reads their accents.
RAPIDOCR_LANGS = frozenset(
    {"eng", "fra", "deu", "spa", "por", "ita", "nld", "dan", "nor", "swe", "pol", "ces"}
)


def rapidocr_reads(lang: str) -> bool:
    """Whether RapidOCR's bundled model can read every language of ``lang`` (``fra+eng``)."""
    return all(part in RAPIDOCR_LANGS for part in lang.split("+"))


def best_engine(name: str | None = None, lang: str = DEFAULT_LANG) -> OcrEngine:
    """The engine asked for (see ENGINE_CHOICES; None means auto), or the other if it is
    missing or fails to load (one logged line); MissingOcrEngine when none works.

    Args:
        name: an engine's name, or None for auto.
        lang: Tesseract's languages (``deu+eng``); MissingOcrEngine names a missing pack.
    """
    from vision.ocr.auto import AutoEngine, LazyEngine

    wanted = name or DEFAULT_ENGINE
    if wanted not in ENGINE_CHOICES:
        raise MissingOcrEngine(
            f"unknown OCR engine {wanted!r}: use one of {', '.join(ENGINE_CHOICES)}"
        )
    if wanted == "auto":
        tess = open_engine(TESSERACT_PRIORITY, lang)
        # RapidOCR is loaded when a page first needs it
        rapid = (
            LazyEngine(RapidOcrEngine) if RapidOcrEngine.check() and rapidocr_reads(lang) else None
        )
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
    engine = open_engine(first, lang)
    if engine is not None:
        return engine
    fallback = TESSERACT_PRIORITY if wanted == "rapidocr" else (RapidOcrEngine,)
    if wanted in ("tesserocr", "pytesseract"):
        fallback = (*(c for c in TESSERACT_PRIORITY if c.name != wanted), RapidOcrEngine)
    engine = open_engine(fallback, lang)
    if engine is None:
        raise MissingOcrEngine(
            f"OCR engine {wanted!r} is not available, nor any other: install tesseract-ocr "
            "and tesseract-ocr-eng"
        )
    log.warning("OCR engine %s is not available; reading with %s", wanted, engine.name)
    return engine
