"""Choosing an OCR engine: a priority list plus each engine's side-effect-free check()."""

from __future__ import annotations

from vision.errors import MissingOcrEngine
from vision.ocr.base import DEFAULT_LANG, OcrEngine
from vision.ocr.pytesseract_engine import PytesseractEngine
from vision.ocr.tesserocr_engine import TesserocrEngine

PRIORITY: tuple[type[OcrEngine], ...] = (TesserocrEngine, PytesseractEngine)


def available_engines() -> list[type[OcrEngine]]:
    return [cls for cls in PRIORITY if cls.check()]


def best_engine(name: str | None = None, lang: str = DEFAULT_LANG) -> OcrEngine:
    """The first engine that works here, or the one named ('tesserocr' or 'pytesseract').

    Args:
        name: an engine's name, or None for the first that works.
        lang: Tesseract's languages (``deu+eng``); MissingOcrEngine names a missing pack.
    """
    for cls in PRIORITY:
        if name and cls.name != name:
            continue
        if cls.check():
            return cls(lang=lang)  # type: ignore[call-arg]
    wanted = f"OCR engine {name!r}" if name else "Tesseract"
    raise MissingOcrEngine(
        f"{wanted} is not available: install tesseract-ocr and tesseract-ocr-eng"
    )
