from __future__ import annotations

import itertools

import cv2
import numpy as np

from vision.boxes import Box, Word
from vision.ocr.base import OcrEngine, OcrResult, PageSegMode
from vision.preprocess import binarize, clean_binary, estimate_text_height, word_boxes
from vision.read_page import read_straightened_lines
from vision.text_lines import chain_lines, page_is_warped, straighten

LINES = [
    "the quick brown fox jumps over the lazy dog again",
    "pack my box with five dozen liquor jugs today now",
    "how vexingly quick daft zebras jump over the fence",
    "sphinx of black quartz judge my vow said the clerk",
]


def _page(angle_deg: float) -> np.ndarray:
    img = np.full((700, 1400), 240, np.uint8)
    for i, text in enumerate(LINES):
        cv2.putText(img, text, (60, 150 + i * 110), cv2.FONT_HERSHEY_SIMPLEX, 1.3, 20, 3)
    rot = cv2.getRotationMatrix2D((700, 350), angle_deg, 1.0)
    return cv2.warpAffine(img, rot, (1400, 700), borderValue=240)


def _lines(gray: np.ndarray):  # type: ignore[no-untyped-def]
    ink = clean_binary(binarize(gray))
    th = estimate_text_height(ink)
    return chain_lines(word_boxes(ink, th), th)


def test_straight_page_is_not_warped_and_each_line_is_one_chain() -> None:
    lines = _lines(_page(0))
    long_lines = [ln for ln in lines if len(ln.boxes) >= 3]
    assert len(long_lines) == 4
    assert not page_is_warped(lines)


def test_tilted_page_is_warped_and_lines_follow_the_tilt() -> None:
    lines = _lines(_page(6))
    long_lines = [ln for ln in lines if len(ln.boxes) >= 3]
    assert len(long_lines) == 4
    assert page_is_warped(lines)
    for ln in long_lines:
        assert -7.5 < ln.angle_deg < -4.5  # image y grows downwards: counter-clockwise is negative


def test_straightened_strip_holds_the_line_level() -> None:
    gray = _page(6)
    line = max(_lines(gray), key=lambda ln: ln.x1 - ln.x0)
    strip = straighten(gray, line)
    ink_rows = np.where((strip < 128).sum(axis=1) > 0)[0]
    # the whole line's ink sits in a band little taller than the letters themselves
    assert ink_rows.max() - ink_rows.min() < line.height_px * 1.6


def _ink_spans(ink: np.ndarray, min_gap_px: int) -> list[Box]:
    """Boxes of the runs of inked columns in a straightened strip (words, roughly)."""
    mid = ink[ink.shape[0] // 3 : 2 * ink.shape[0] // 3]  # the letters' bodies, not neighbours
    cols = np.where(mid.any(axis=0))[0]
    spans, start = [], cols[0]
    for a, b in itertools.pairwise(cols):
        if b - a > min_gap_px:
            spans.append((start, a))
            start = b
    spans.append((start, cols[-1]))
    out = []
    for x0, x1 in spans:
        rows = np.where(ink[:, x0 : x1 + 1].any(axis=1))[0]
        out.append(Box(int(x0), int(rows[0]), int(x1 - x0 + 1), int(rows[-1] - rows[0] + 1)))
    return out


def test_word_boxes_read_in_the_straightened_strip_cover_the_printed_words_on_the_page() -> None:
    from vision.read_page import STRAIGHTEN_PAD, strip_box_to_page

    gray = _page(6)
    line = max(_lines(gray), key=lambda ln: ln.x1 - ln.x0)
    factor = 2.0  # read_page enlarges the strip before Tesseract reads it
    strip = straighten(gray, line, STRAIGHTEN_PAD)
    strip = cv2.resize(strip, None, fx=factor, fy=factor, interpolation=cv2.INTER_CUBIC)
    in_strip = _ink_spans(strip < 128, min_gap_px=round(line.height_px * 0.2 * factor))
    assert len(in_strip) >= 3  # the line's words (close ones run together), as boxes
    mapped = np.zeros(gray.shape, bool)
    boxed_px = 0
    for b in in_strip:
        m = strip_box_to_page(b, line, factor)
        mapped[m.y : m.y2, m.x : m.x2] = True
        boxed_px += m.area
    region = np.zeros(gray.shape, bool)
    for b in line.boxes:
        region[b.y : b.y2, b.x : b.x2] = True
    printed = (gray < 128) & region  # the line's ink on the tilted page
    # every printed pixel of the line lies in some mapped word box ...
    assert (printed & mapped).sum() >= 0.99 * printed.sum()
    # ... and the boxes are about as tight as the words' own boxes found on the page
    assert boxed_px <= 1.3 * sum(b.area for b in line.boxes)


class _ScriptedEngine(OcrEngine):
    """Reads each straightened line as the next scripted reading (strip px boxes)."""

    name = "scripted"

    def __init__(self, readings: list[list[tuple[str, float, int]]]) -> None:
        self.readings = list(readings)

    @classmethod
    def check(cls) -> bool:
        return True

    def recognize(
        self, image: np.ndarray, psm: PageSegMode = PageSegMode.AUTO, dpi: int = 300
    ) -> OcrResult:
        words = self.readings.pop(0) if self.readings else []
        return OcrResult([Word(t, Box(40, 10, 30, h), c, 0) for t, c, h in words])


def test_straightened_lines_reading_as_texture_are_left_out_but_lone_numbers_kept() -> None:
    gray = _page(6)
    lines = [ln for ln in _lines(gray) if len(ln.boxes) >= 3]
    assert len(lines) == 4
    engine = _ScriptedEngine(
        [
            [("4", 92.0, 12)],  # wood grain read surely as a digit, but tiny: texture
            [("x", 70.0, 30), ("A,", 80.0, 30)],  # two fragments: texture
            [("37", 88.0, 32)],  # a page number, as tall as the text (32 px in the strip)
            [("jugs", 90.0, 32)],
        ]
    )
    text_h = min(ln.height_px for ln in lines)  # strips are enlarged to make this 32 px
    words = read_straightened_lines(gray, lines, engine, text_h)
    assert [w.text for w in words] == ["37", "jugs"]
    assert [w.line for w in words] == [0, 1]
