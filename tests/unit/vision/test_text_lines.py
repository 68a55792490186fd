from __future__ import annotations

import cv2
import numpy as np

from vision.preprocess import binarize, clean_binary, estimate_text_height, word_boxes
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
