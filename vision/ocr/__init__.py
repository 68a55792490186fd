"""Tesseract behind one OcrEngine interface: in-process tesserocr, or pytesseract's subprocess."""

from __future__ import annotations

from vision.ocr.base import OcrEngine, OcrResult, PageSegMode, find_tessdata
from vision.ocr.select import available_engines, best_engine

__all__ = [
    "OcrEngine",
    "OcrResult",
    "PageSegMode",
    "available_engines",
    "best_engine",
    "find_tessdata",
]
