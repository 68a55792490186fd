"""The OcrEngine interface and what the engines share."""

from __future__ import annotations

import enum
import os
import re
import shutil
import subprocess
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from vision.boxes import Box, Word, text_of
from vision.errors import MissingOcrEngine

DEFAULT_LANG = "eng"


class PageSegMode(enum.IntEnum):
    """Tesseract's page segmentation modes that Finger-Eye uses."""

    AUTO = 3  # whole page, columns found by Tesseract's layout analysis
    SINGLE_COLUMN = 4
    SINGLE_BLOCK = 6
    SINGLE_LINE = 7
    SINGLE_WORD = 8
    SPARSE = 11


@dataclass
class OcrResult:
    words: list[Word] = field(default_factory=list)

    @property
    def text(self) -> str:
        return text_of(self.words)

    @property
    def mean_conf(self) -> float:
        return float(np.mean([w.conf for w in self.words])) if self.words else 0.0


class OcrEngine(ABC):
    """One OCR engine (a way of running Tesseract, or RapidOCR). ``check()`` has no side
    effects.

    ``lang`` is Tesseract's language string (``eng``, ``deu``, ``deu+eng``), fixed per engine.
    """

    name: str = "ocr"
    lang: str = DEFAULT_LANG

    @classmethod
    @abstractmethod
    def check(cls) -> bool:
        """Whether this engine can run here (library or program and eng data present)."""

    @abstractmethod
    def recognize(
        self, image: np.ndarray, psm: PageSegMode = PageSegMode.AUTO, dpi: int = 300
    ) -> OcrResult:
        """Words with boxes, confidence and line numbers, in Tesseract's reading order."""

    def recognize_text(
        self, image: np.ndarray, psm: PageSegMode = PageSegMode.SINGLE_WORD
    ) -> tuple[str, float]:
        """Text and mean confidence of a small crop (a word or a line)."""
        result = self.recognize(image, psm)
        return " ".join(w.text for w in result.words), result.mean_conf

    def layout_blocks(self, image: np.ndarray) -> list[Box]:
        """Text blocks (columns, paragraphs) in reading order; empty if the engine has none."""
        return []

    def close(self) -> None:  # noqa: B027 - engines without resources need nothing
        """Free the engine's resources."""


_LANG_DIR = re.compile(r'"([^"]+)"')


@lru_cache(maxsize=1)
def find_tessdata() -> Path:
    """The folder holding Tesseract's eng.traineddata (Debian's, unless TESSDATA_PREFIX says)."""
    candidates = []
    if os.environ.get("TESSDATA_PREFIX"):
        candidates.append(Path(os.environ["TESSDATA_PREFIX"]))
    exe = shutil.which("tesseract")
    if exe:
        try:
            out = subprocess.run(
                [exe, "--list-langs"], capture_output=True, text=True, timeout=10, check=False
            )
            match = _LANG_DIR.search(out.stdout + out.stderr)
            if match:
                candidates.append(Path(match.group(1)))
        except (OSError, subprocess.TimeoutExpired):
            pass
    candidates += [
        Path("/usr/share/tesseract-ocr/5/tessdata"),
        Path("/usr/share/tesseract-ocr/4.00/tessdata"),
        Path("/usr/share/tessdata"),
    ]
    for c in candidates:
        if (c / "eng.traineddata").is_file():
            return c
    raise MissingOcrEngine(
        "Tesseract's English data (eng.traineddata) is missing: install tesseract-ocr-eng"
    )


def installed_languages() -> frozenset[str]:
    """The Tesseract languages whose traineddata is installed (``eng``, ``deu``, ...)."""
    try:
        folder = find_tessdata()
    except MissingOcrEngine:
        return frozenset()
    return frozenset(p.name.removesuffix(".traineddata") for p in folder.glob("*.traineddata"))


def check_lang(lang: str) -> str:
    """``lang`` if all its traineddata is installed; a MissingOcrEngine naming the package."""
    wanted = [code for code in lang.split("+") if code]
    if not wanted:
        raise MissingOcrEngine("no OCR language given")
    have = installed_languages()
    missing = [code for code in wanted if code not in have]
    if missing:
        packages = " ".join(f"tesseract-ocr-{code}" for code in missing)
        raise MissingOcrEngine(
            f"Tesseract's {'+'.join(missing)} data is missing: install {packages}"
        )
    return "+".join(wanted)
