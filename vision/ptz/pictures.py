"""Photographs on the page, found on the zoomed views and masked out of the layout.

A photograph binarizes into speckle and a broken outline. Tesseract's layout analysis takes
those for text blocks and reads the columns around them out of order: Tesseract on the 300 dpi
scan of 8087_054.3B read 93.2 % of the words in order; the same scan binarized as the cuts are,
66.0 % (recall unchanged); with the photograph whited out, 93.2 % again (measured 2026-12-13).
So the photograph has to go as a whole, outline included.

On print, a closing wider than any stroke leaves the paper: flat, changing only with the light.
On a photograph it leaves the picture's own dark tones. A place whose "paper" is much darker
than the brightest paper within a centimetre is picture, or a stroke thicker than 2 mm (a
headline); pictures are also large. The light changes far more slowly than that (a shadow's
edge takes about 30 mm), so shadows and gradients are not pictures.

The test runs once per view at the view's own resolution (cheap: 640 x 480), every view's
finding is gathered in one low-resolution map of the board, where a photograph split between
views is whole again, and the map's large regions are filled and grown a little.
"""

from __future__ import annotations

import cv2
import numpy as np

from vision.ptz import geometry as g

MAP_PX_PER_MM = 2.0
MAP_MARGIN_MM = 20.0  # cuts may reach a little beyond the board
PAPER_KERNEL_MM = 2.2  # wider than any stroke of body text
REFERENCE_MM = 10.0  # the brightest paper nearby is looked for this far
DARK_RATIO = 0.55  # a shadow keeps 0.38 of the light at its darkest, with a 30 mm soft edge
JOIN_MM = 3.0  # dark patches of one photograph this close are one
MIN_PICTURE_MM = 12.0  # a picture's narrower side; a headline's stroke is a few mm
MIN_SOLIDITY = 0.5  # a picture fills its outline; the dark table around a page is a thin ring
GROW_MM = 1.5  # the photograph's outline and its blur


def _kernel(px: float) -> np.ndarray:
    k = max(3, round(px) | 1)
    return cv2.getStructuringElement(cv2.MORPH_RECT, (k, k))


def view_px_per_mm(h2: np.ndarray, frame_px_per_mm: float) -> float:
    """The view's resolution on the table near its centre (H2 maps view px to frame px)."""
    c = np.array([[g.FRAME_W / 2, g.FRAME_H / 2], [g.FRAME_W / 2 + 1, g.FRAME_H / 2]])
    q = g.apply_h(h2, c)
    return frame_px_per_mm / max(1e-6, float(np.linalg.norm(q[1] - q[0])))


def paper_level(view_gray: np.ndarray, px_per_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """The view's paper level (a closing wider than any stroke, smoothed) and where it is far
    darker than the brightest paper within REFERENCE_MM (uint8 0/1)."""
    smooth = cv2.GaussianBlur(view_gray, (3, 3), 0)
    k = _kernel(px_per_mm * PAPER_KERNEL_MM)
    paper = cv2.blur(cv2.morphologyEx(smooth, cv2.MORPH_CLOSE, k), k.shape[::-1])
    reference = cv2.dilate(paper, _kernel(px_per_mm * REFERENCE_MM))
    dark = paper.astype(np.float32) < DARK_RATIO * reference.astype(np.float32)
    return paper, dark.astype(np.uint8)


def board_to_map(calib_frame_px_per_mm: float) -> np.ndarray:
    """Frame pixels -> picture-map pixels."""
    s = MAP_PX_PER_MM / calib_frame_px_per_mm
    margin_px = MAP_MARGIN_MM * MAP_PX_PER_MM
    return g.translation(margin_px, margin_px) @ g.scaling(s)


def picture_map(
    views: list[np.ndarray],
    h2s: list[np.ndarray],
    board_mm: tuple[float, float],
    frame_px_per_mm: float,
) -> np.ndarray:
    """The board's photographs (uint8 0/1, MAP_PX_PER_MM, origin MAP_MARGIN_MM before the board).

    The paper test marks a photograph's edge and its contrasty parts; a photograph's
    uniformly dark middle is "paper" to it. So every region the marks enclose is filled when it
    is darker inside than the paper just outside the marks: that is a photograph, while the
    ring of dark table the test draws around the page encloses bright paper and stays a ring
    (and is then dropped, being thin)."""
    size = (
        int((board_mm[0] + 2 * MAP_MARGIN_MM) * MAP_PX_PER_MM),
        int((board_mm[1] + 2 * MAP_MARGIN_MM) * MAP_PX_PER_MM),
    )
    to_map = board_to_map(frame_px_per_mm)
    found = np.zeros((size[1], size[0]), np.uint8)
    level = np.zeros((size[1], size[0]), np.uint8)
    for view, h2 in zip(views, h2s, strict=True):
        paper, dark = paper_level(view, view_px_per_mm(h2, frame_px_per_mm))
        m = to_map @ h2
        np.maximum(found, cv2.warpPerspective(dark, m, size, flags=cv2.INTER_NEAREST), out=found)
        np.maximum(level, cv2.warpPerspective(paper, m, size, flags=cv2.INTER_LINEAR), out=level)
    joined = cv2.morphologyEx(found, cv2.MORPH_CLOSE, _kernel(MAP_PX_PER_MM * JOIN_MM))
    band = _kernel(MAP_PX_PER_MM * 8.0)
    # Every boundary, not only the outermost: a photograph lies inside the page's ring.
    contours, _ = cv2.findContours(joined, cv2.RETR_LIST, cv2.CHAIN_APPROX_SIMPLE)
    out: np.ndarray = np.zeros_like(found)
    for c in contours:
        if min(cv2.minAreaRect(c)[1]) < MIN_PICTURE_MM * MAP_PX_PER_MM:
            continue
        filled = np.zeros_like(joined)
        cv2.drawContours(filled, [c], -1, 1, thickness=cv2.FILLED)
        holes = (filled > 0) & (joined == 0)
        outside = (cv2.dilate(filled, band) > 0) & (filled == 0) & (level > 0)
        if holes.any() and outside.any():
            dark_inside = np.median(level[holes]) < DARK_RATIO * np.median(level[outside])
            region = filled if dark_inside else joined * filled
        else:
            region = joined * filled
        if int(region.sum()) >= MIN_SOLIDITY * int(filled.sum()):
            np.maximum(out, region.astype(np.uint8), out=out)
    if out.any():
        out = cv2.dilate(out, _kernel(MAP_PX_PER_MM * GROW_MM * 2))
    return out


def mask_pictures(
    layout: np.ndarray, pictures: np.ndarray, origin: tuple[int, int], frame_px_per_mm: float
) -> np.ndarray:
    """The layout with every photograph whited out (origin: the layout's frame position)."""
    if not pictures.any():
        return layout
    map_to_layout = g.translation(-origin[0], -origin[1]) @ np.linalg.inv(
        board_to_map(frame_px_per_mm)
    )
    h, w = layout.shape[:2]
    inside = cv2.warpPerspective(pictures, map_to_layout, (w, h), flags=cv2.INTER_NEAREST)
    out = layout.copy()
    out[inside > 0] = 255
    return out
