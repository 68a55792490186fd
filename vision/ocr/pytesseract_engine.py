"""Tesseract as a subprocess through pytesseract: the portable path."""

from __future__ import annotations

import importlib.util
import shutil

import numpy as np

from vision.boxes import Box, Word
from vision.errors import MissingOcrEngine
from vision.ocr.base import (
    DEFAULT_LANG,
    OcrEngine,
    OcrResult,
    PageSegMode,
    check_lang,
    find_tessdata,
)

TIMEOUT_S = 60


class PytesseractEngine(OcrEngine):
    name = "pytesseract"

    def __init__(self, lang: str = DEFAULT_LANG) -> None:
        if not self.check():
            raise MissingOcrEngine("tesseract is not installed: install tesseract-ocr-eng")
        self.lang = check_lang(lang)
        import pytesseract

        self._pt = pytesseract
        self._tessdata = find_tessdata()

    @classmethod
    def check(cls) -> bool:
        if importlib.util.find_spec("pytesseract") is None or not shutil.which("tesseract"):
            return False
        try:
            find_tessdata()
        except MissingOcrEngine:
            return False
        return True

    def recognize(
        self, image: np.ndarray, psm: PageSegMode = PageSegMode.AUTO, dpi: int = 300
    ) -> OcrResult:
        img = image[:, :, ::-1] if image.ndim == 3 else image
        data = self._pt.image_to_data(
            np.ascontiguousarray(img),
            lang=self.lang,
            config=f"--psm {int(psm)} --dpi {dpi} --tessdata-dir {self._tessdata}",
            output_type=self._pt.Output.DICT,
            timeout=TIMEOUT_S,
        )
        words: list[Word] = []
        line_ids: dict[tuple[int, int, int], int] = {}
        for i, text in enumerate(data["text"]):
            if not text or not text.strip():
                continue
            key = (data["block_num"][i], data["par_num"][i], data["line_num"][i])
            line = line_ids.setdefault(key, len(line_ids))
            words.append(
                Word(
                    text.strip(),
                    Box(data["left"][i], data["top"][i], data["width"][i], data["height"][i]),
                    float(data["conf"][i]),
                    line,
                )
            )
        return OcrResult(words)
