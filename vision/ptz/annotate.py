"""The research's demo view of one word: the zoom-0 frame with the word in a red rectangle, the
word's enlarged binarized form above it, and the braille cells being sent, drawn as dots."""

from __future__ import annotations

import cv2
import numpy as np

from vision.boxes import Box

RED = (0, 0, 255)
DOT_POSITIONS = {
    1: (0, 0),
    2: (0, 1),
    3: (0, 2),
    4: (1, 0),
    5: (1, 1),
    6: (1, 2),
    7: (0, 3),
    8: (1, 3),
}


def draw_cells(cells_dots: list[tuple[int, ...]], height_px: int = 90) -> np.ndarray:
    """Braille cells as raised (black) and flat (grey ring) dots on white."""
    pitch = height_px // 4
    cell_w = pitch * 3
    img = np.full((height_px, max(1, len(cells_dots)) * cell_w + pitch), 255, np.uint8)
    r = max(2, pitch // 3)
    for i, dots in enumerate(cells_dots):
        for dot, (cx, cy) in DOT_POSITIONS.items():
            if dot > 6:
                continue
            centre = (pitch + i * cell_w + cx * pitch, pitch // 2 + 6 + cy * pitch)
            if dot in dots:
                cv2.circle(img, centre, r, 0, -1, cv2.LINE_AA)
            else:
                cv2.circle(img, centre, r, 200, 1, cv2.LINE_AA)
    return cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)


def demo_view(
    zoom0: np.ndarray,
    box0: Box,
    word_binary: np.ndarray,
    cells_dots: list[tuple[int, ...]],
    text: str,
) -> np.ndarray:
    """One picture: enlarged word and its braille on top, the zoom-0 frame with the box below."""
    frame = zoom0.copy() if zoom0.ndim == 3 else cv2.cvtColor(zoom0, cv2.COLOR_GRAY2BGR)
    cv2.rectangle(frame, (box0.x, box0.y), (box0.x2, box0.y2), RED, 2)
    width = frame.shape[1]
    word = word_binary if word_binary.ndim == 3 else cv2.cvtColor(word_binary, cv2.COLOR_GRAY2BGR)
    scale = min(3.0, (width - 20) / max(1, word.shape[1]), 120 / max(1, word.shape[0]))
    word = cv2.resize(word, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
    cells = draw_cells(cells_dots)
    if cells.shape[1] > width - 20:
        f = (width - 20) / cells.shape[1]
        cells = cv2.resize(cells, None, fx=f, fy=f, interpolation=cv2.INTER_AREA)
    band_h = word.shape[0] + cells.shape[0] + 50
    band = np.full((band_h, width, 3), 255, np.uint8)
    band[10 : 10 + word.shape[0], 10 : 10 + word.shape[1]] = word
    y = 20 + word.shape[0]
    band[y : y + cells.shape[0], 10 : 10 + cells.shape[1]] = cells
    label = "".join(ch if ord(ch) < 128 else "?" for ch in text)[:40]
    cv2.putText(
        band, label, (10, band_h - 12), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (0, 0, 0), 1, cv2.LINE_AA
    )
    return np.vstack([band, frame])
