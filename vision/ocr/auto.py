"""`auto`: Tesseract and RapidOCR together, each where it reads best.

Measured on the shared pages (docs/ocr.md): Tesseract reads clean print at 300 dpi best and gives
the reading order of columns; RapidOCR reads small, low-resolution and photographed print far
better. :func:`vision.read_auto.read_page_auto` decides per page and merges per line; this class
only holds the two engines, and stands in for whichever one is missing.
"""

from __future__ import annotations

import logging

import numpy as np

from vision.boxes import Box
from vision.errors import MissingOcrEngine
from vision.ocr.base import OcrEngine, OcrResult, PageSegMode

log = logging.getLogger(__name__)


class LazyEngine(OcrEngine):
    """An engine loaded on its first use: `auto` on clean print may never need RapidOCR, and
    then never pays its ~120 MB and its load time."""

    def __init__(self, cls: type[OcrEngine]) -> None:
        self._cls = cls
        self.name = cls.name
        self._engine: OcrEngine | None = None

    @classmethod
    def check(cls) -> bool:
        return True

    @property
    def loaded(self) -> bool:
        return self._engine is not None

    def engine(self) -> OcrEngine:
        if self._engine is None:
            self._engine = self._cls()  # MissingOcrEngine if its models cannot load
        return self._engine

    def recognize(
        self, image: np.ndarray, psm: PageSegMode = PageSegMode.AUTO, dpi: int = 300
    ) -> OcrResult:
        return self.engine().recognize(image, psm, dpi)

    def recognize_text(
        self, image: np.ndarray, psm: PageSegMode = PageSegMode.SINGLE_WORD
    ) -> tuple[str, float]:
        return self.engine().recognize_text(image, psm)

    def close(self) -> None:
        if self._engine is not None:
            self._engine.close()
            self._engine = None


class AutoEngine(OcrEngine):
    """Both engines; either may be missing (then the other does everything)."""

    name = "auto"

    def __init__(self, tesseract: OcrEngine | None, rapid: OcrEngine | None) -> None:
        if tesseract is None and rapid is None:
            raise MissingOcrEngine("no OCR engine is available: install tesseract-ocr-eng")
        self.tesseract = tesseract
        self.rapid = rapid

    @classmethod
    def check(cls) -> bool:
        from vision.ocr.select import available_engines

        return bool(available_engines())

    @property
    def parts(self) -> str:
        """The engines in use, as `doctor` and `--json` report them."""
        names = [e.name for e in (self.tesseract, self.rapid) if e is not None]
        return "+".join(names)

    def recognize(
        self, image: np.ndarray, psm: PageSegMode = PageSegMode.AUTO, dpi: int = 300
    ) -> OcrResult:
        """A crop or page read by both engines; the surer reading wins."""
        readings = []
        for engine in (self.tesseract, self.rapid):
            if engine is None:
                continue
            try:
                readings.append(engine.recognize(image, psm, dpi))
            except Exception as exc:  # one engine failing leaves the other
                log.warning(
                    "OCR engine %s failed on a crop (%s); using the other", engine.name, exc
                )
        if not readings:
            return OcrResult([])
        return max(readings, key=lambda r: r.mean_conf if r.words else -1.0)

    def layout_blocks(self, image: np.ndarray) -> list[Box]:
        return self.tesseract.layout_blocks(image) if self.tesseract is not None else []

    def close(self) -> None:
        for engine in (self.tesseract, self.rapid):
            if engine is not None:
                engine.close()
