"""The paper's preprocessing: Gaussian smoothing, adaptive Gaussian threshold, connected
components grouped into word boxes."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from vision.boxes import Box


@dataclass(frozen=True)
class PreprocessSettings:
    blur_ksize: int = 3
    # Block size of the adaptive threshold as a fraction of the image's short side; text strokes
    # need a block several times the stroke width, uneven light needs it small against the page.
    block_fraction: float = 0.04
    threshold_c: int = 12


def smooth(gray: np.ndarray, ksize: int = 3) -> np.ndarray:
    """Gaussian smoothing to take out sensor noise before thresholding."""
    k = max(1, ksize | 1)
    return cv2.GaussianBlur(gray, (k, k), 0)


def binarize(gray: np.ndarray, settings: PreprocessSettings | None = None) -> np.ndarray:
    """Adaptive Gaussian threshold; ink is 255 on 0 (so connected components are the ink).

    The same pixels as ``cv2.adaptiveThreshold(..., ADAPTIVE_THRESH_GAUSSIAN_C,
    THRESH_BINARY_INV, ...)`` (a test compares them), built from its own steps in 8-bit images:
    OpenCV's function holds about 8 bytes a pixel at once (94 MB on a 12 MP photo), these ops 3.
    """
    s = settings or PreprocessSettings()
    block = int(min(gray.shape[:2]) * s.block_fraction) | 1
    block = max(block, 15)
    src = smooth(gray, s.blur_ksize)
    kernel = cv2.getGaussianKernel(block, 0)
    # (GaussianBlur differs from adaptiveThreshold on ~0.03% of pixels; this filter matches it)
    mean = cv2.sepFilter2D(
        src, -1, kernel, kernel, borderType=cv2.BORDER_REPLICATE | cv2.BORDER_ISOLATED
    )
    # ink where src - mean <= -delta, OpenCV rounding delta up for THRESH_BINARY_INV
    delta = int(np.ceil(s.threshold_c))
    if delta <= 0:
        # a negative C (paper darker than its surroundings counts as ink): OpenCV's own path
        return cv2.adaptiveThreshold(
            src, 255, cv2.ADAPTIVE_THRESH_GAUSSIAN_C, cv2.THRESH_BINARY_INV, block, s.threshold_c
        )
    dark_enough = cv2.compare(mean, delta, cv2.CMP_GE)  # type: ignore[call-overload]
    # below delta no pixel can be ink; the subtraction saturates at 0 there, masked out
    cv2.subtract(mean, delta, dst=mean)  # type: ignore[call-overload]
    ink = cv2.compare(src, mean, cv2.CMP_LE)
    del src, mean
    return cv2.bitwise_and(ink, dark_enough, dst=ink)


def clean_binary(ink: np.ndarray, min_area: int = 4) -> np.ndarray:
    """Drop specks and large non-text blobs (photos, page edges, shadows) from an ink mask."""
    n, labels, stats, _ = cv2.connectedComponentsWithStats(ink, connectivity=8)
    if n <= 1:
        return ink
    h_img, w_img = ink.shape[:2]
    areas = stats[:, cv2.CC_STAT_AREA]
    widths = stats[:, cv2.CC_STAT_WIDTH]
    heights = stats[:, cv2.CC_STAT_HEIGHT]
    keep = (areas >= min_area) & (heights < h_img * 0.2) & (widths < w_img * 0.5)
    # A solid blob that fills most of a tall box is a dark region, not a letter.
    fill = areas / np.maximum(1, widths * heights)
    keep &= ~((fill > 0.9) & (heights > 40))
    keep[0] = False
    # one byte a pixel: indexing a uint8 table by the labels (np.where made an int64 copy,
    # 8 bytes a pixel, 96 MB on a 12 MP photo)
    table = np.where(keep, 255, 0).astype(np.uint8)
    return table[labels]


def estimate_text_height(ink: np.ndarray) -> float:
    """Median height of letter-sized components: the page's x-height-ish scale in pixels."""
    _n, _, stats, _ = cv2.connectedComponentsWithStats(ink, connectivity=8)
    heights = stats[1:, cv2.CC_STAT_HEIGHT]
    widths = stats[1:, cv2.CC_STAT_WIDTH]
    good = heights[(heights >= 4) & (widths >= 2) & (heights < ink.shape[0] * 0.1)]
    return float(np.median(good)) if good.size else 10.0


def word_boxes(ink: np.ndarray, text_height: float | None = None) -> list[Box]:
    """Group ink components into word boxes by closing the gaps between letters of a word."""
    if ink.size == 0 or not ink.any():
        return []
    th = text_height or estimate_text_height(ink)
    gap = max(2, round(th * 0.45))
    kernel = cv2.getStructuringElement(cv2.MORPH_RECT, (gap, max(1, round(th * 0.25))))
    merged = cv2.dilate(ink, kernel)
    _n, _, stats, _ = cv2.connectedComponentsWithStats(merged, connectivity=8)
    boxes = []
    half_w, half_h = gap // 2, max(1, round(th * 0.25)) // 2
    for x, y, w, h, _area in stats[1:]:
        if h < max(3, th * 0.35) or w < 2:
            continue
        boxes.append(
            Box(
                int(x + half_w),
                int(y + half_h),
                int(max(1, w - 2 * half_w)),
                int(max(1, h - 2 * half_h)),
            )
        )
    return boxes


def reading_order(boxes: list[Box]) -> list[list[Box]]:
    """Boxes grouped into lines (top to bottom), each line left to right.

    Suits single-column text and close views; multi-column pages get their order from
    Tesseract's layout analysis instead.
    """
    if not boxes:
        return []
    heights = sorted(b.h for b in boxes)
    median_h = heights[len(heights) // 2]
    lines: list[list[Box]] = []
    for box in sorted(boxes, key=lambda b: b.cy):
        for line in lines:
            ref = line[-1]
            if abs(box.cy - ref.cy) < median_h * 0.6:
                line.append(box)
                break
        else:
            lines.append([box])
    for line in lines:
        line.sort(key=lambda b: b.x)
    lines.sort(key=lambda ln: sum(b.cy for b in ln) / len(ln))
    return lines
