"""Tesseract behind one OcrEngine interface: in-process tesserocr, or pytesseract's subprocess."""

from __future__ import annotations

from vision.ocr.base import (
    DEFAULT_LANG,
    OcrEngine,
    OcrResult,
    PageSegMode,
    check_lang,
    find_tessdata,
    installed_languages,
)
from vision.ocr.select import available_engines, best_engine

__all__ = [
    "DEFAULT_LANG",
    "OcrEngine",
    "OcrResult",
    "PageSegMode",
    "available_engines",
    "best_engine",
    "check_lang",
    "find_tessdata",
    "installed_languages",
]
