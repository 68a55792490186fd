"""In-process Tesseract through tesserocr (about 7 ms a word against 120 ms for a subprocess)."""

from __future__ import annotations

import importlib.util
import threading
from typing import Any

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


class TesserocrEngine(OcrEngine):
    name = "tesserocr"

    def __init__(self, lang: str = DEFAULT_LANG) -> None:
        self.lang = check_lang(lang)
        try:
            import tesserocr
        except ImportError as exc:
            raise MissingOcrEngine("tesserocr is not installed") from exc
        self._tesserocr = tesserocr
        self._api: Any = tesserocr.PyTessBaseAPI(
            path=str(find_tessdata()) + "/", lang=self.lang, psm=tesserocr.PSM.AUTO
        )
        self._lock = threading.Lock()

    @classmethod
    def check(cls) -> bool:
        if importlib.util.find_spec("tesserocr") is None:
            return False
        try:
            find_tessdata()
        except MissingOcrEngine:
            return False
        return True

    def recognize(
        self, image: np.ndarray, psm: PageSegMode = PageSegMode.AUTO, dpi: int = 300
    ) -> OcrResult:
        t = self._tesserocr
        img = np.ascontiguousarray(image)
        if img.ndim == 3:
            img = np.ascontiguousarray(img[:, :, ::-1])  # BGR -> RGB
        h, w = img.shape[:2]
        bpp = 1 if img.ndim == 2 else img.shape[2]
        words: list[Word] = []
        with self._lock:
            api = self._api
            api.SetPageSegMode(int(psm))
            api.SetImageBytes(img.tobytes(), w, h, bpp, w * bpp)
            api.SetSourceResolution(dpi)
            api.Recognize()
            it = api.GetIterator()
            line = -1
            level = t.RIL.WORD
            if it is not None and not it.Empty(level):
                while True:
                    if it.IsAtBeginningOf(t.RIL.TEXTLINE):
                        line += 1
                    text = it.GetUTF8Text(level)
                    if text and text.strip():
                        bbox = it.BoundingBox(level)
                        if bbox is not None:
                            x1, y1, x2, y2 = bbox
                            words.append(
                                Word(
                                    text.strip(),
                                    Box(x1, y1, x2 - x1, y2 - y1),
                                    float(it.Confidence(level)),
                                    max(line, 0),
                                )
                            )
                    if not it.Next(level):
                        break
            api.Clear()
        return OcrResult(words)

    def layout_blocks(self, image: np.ndarray) -> list[Box]:
        """Tesseract's layout analysis alone (no recognition): its blocks in reading order."""
        t = self._tesserocr
        img = np.ascontiguousarray(image if image.ndim == 2 else image[:, :, ::-1])
        h, w = img.shape[:2]
        bpp = 1 if img.ndim == 2 else img.shape[2]
        blocks: list[Box] = []
        with self._lock:
            api = self._api
            api.SetPageSegMode(int(PageSegMode.AUTO))
            api.SetImageBytes(img.tobytes(), w, h, bpp, w * bpp)
            it = api.AnalyseLayout()
            if it is not None and not it.Empty(t.RIL.BLOCK):
                while True:
                    bbox = it.BoundingBox(t.RIL.BLOCK)
                    if bbox is not None:
                        x1, y1, x2, y2 = bbox
                        blocks.append(Box(x1, y1, x2 - x1, y2 - y1))
                    if not it.Next(t.RIL.BLOCK):
                        break
            api.Clear()
        return blocks

    def close(self) -> None:
        with self._lock:
            self._api.End()
