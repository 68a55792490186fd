"""Reading a whole page image: preprocessing, word boxes, Tesseract, words in reading order."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import cv2
import numpy as np

from vision.boxes import Box, Word, text_of
from vision.errors import BadImage
from vision.image_io import to_gray
from vision.ocr.base import OcrEngine, PageSegMode
from vision.preprocess import (
    PreprocessSettings,
    binarize,
    clean_binary,
    estimate_text_height,
    word_boxes,
)

# Tesseract reads best with letters about 20-40 px tall; smaller print is enlarged first.
MIN_TEXT_HEIGHT_PX = 18.0
MAX_UPSCALE = 3.0


@dataclass
class PageReading:
    words: list[Word]
    word_boxes: list[Box]
    text_height_px: float
    timings_ms: dict[str, float] = field(default_factory=dict)

    @property
    def text(self) -> str:
        return text_of(self.words)


def read_page(
    image: np.ndarray,
    engine: OcrEngine,
    settings: PreprocessSettings | None = None,
) -> PageReading:
    """Read every word of a page image (a scan or a photo) in reading order."""
    if image is None or image.size == 0 or min(image.shape[:2]) < 8:
        raise BadImage("the image is empty or too small to hold text")
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    gray = to_gray(image)
    ink = clean_binary(binarize(gray, settings))
    text_h = estimate_text_height(ink)
    scale = 1.0
    if text_h < MIN_TEXT_HEIGHT_PX:
        scale = min(MAX_UPSCALE, MIN_TEXT_HEIGHT_PX / max(text_h, 1.0))
    if scale > 1.01:
        big = cv2.resize(gray, None, fx=scale, fy=scale, interpolation=cv2.INTER_CUBIC)
        ink_for_ocr = clean_binary(binarize(big, settings))
    else:
        ink_for_ocr = ink
    boxes = word_boxes(ink, text_h)
    t1 = time.perf_counter()
    timings["preprocess"] = (t1 - t0) * 1000
    if not boxes:
        return PageReading([], [], text_h, timings)
    result = engine.recognize(255 - ink_for_ocr, PageSegMode.AUTO)
    words = [w for w in result.words if _is_text(w)]
    if scale > 1.01:
        words = [Word(w.text, w.box.scaled(1 / scale), w.conf, w.line) for w in words]
    timings["ocr"] = (time.perf_counter() - t1) * 1000
    return PageReading(words, boxes, text_h, timings)


def _is_text(word: Word) -> bool:
    # Tesseract reads picture fragments as strings of punctuation with low confidence.
    has_alnum = any(ch.isalnum() for ch in word.text)
    return has_alnum or word.conf >= 60
