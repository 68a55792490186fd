"""Text lines found from word boxes, fitted with a curve and straightened, for photographed
pages whose lines are tilted or curled (Tesseract's page layout breaks such lines apart)."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from vision.boxes import Box


@dataclass(frozen=True)
class TextLine:
    boxes: tuple[Box, ...]  # word boxes, left to right
    coeffs: tuple[float, ...]  # centre line y = polyval(coeffs, x), highest power first
    height_px: float

    @property
    def x0(self) -> int:
        return min(b.x for b in self.boxes)

    @property
    def x1(self) -> int:
        return max(b.x2 for b in self.boxes)

    def y_at(self, x: float | np.ndarray) -> np.ndarray:
        return np.polyval(np.asarray(self.coeffs), x)

    @property
    def angle_deg(self) -> float:
        mid = (self.x0 + self.x1) / 2
        slope = np.polyval(np.polyder(np.asarray(self.coeffs)), mid) if len(self.coeffs) > 1 else 0
        return float(np.degrees(np.arctan(slope)))

    @property
    def bounds(self) -> Box:
        b = self.boxes[0]
        for other in self.boxes[1:]:
            b = b.union(other)
        return b


def dominant_slope(boxes: list[Box], text_height: float, max_angle_deg: float = 15.0) -> float:
    """The page's main text direction (dy/dx), from a projection profile of box centres."""
    if len(boxes) < 3:
        return 0.0
    xs = np.array([b.cx for b in boxes])
    ys = np.array([b.cy for b in boxes])
    weights = np.array([b.w for b in boxes], dtype=float)
    bin_px = max(text_height / 2, 2.0)
    best_slope, best_score = 0.0, -1.0
    for angle in np.arange(-max_angle_deg, max_angle_deg + 0.01, 0.5):
        slope = float(np.tan(np.radians(angle)))
        projected = ys - slope * xs
        hist = np.bincount(((projected - projected.min()) / bin_px).astype(int), weights=weights)
        score = float((hist**2).sum())
        if score > best_score:
            best_slope, best_score = slope, score
    return best_slope


def chain_lines(boxes: list[Box], text_height: float) -> list[TextLine]:
    """Chain word boxes into lines by following each line's direction to the right."""
    th = max(text_height, 4.0)
    page_slope = dominant_slope(boxes, th)
    candidates = [b for b in boxes if th * 0.5 <= b.h <= th * 4 and b.w >= th * 0.3]
    remaining = sorted(candidates, key=lambda b: b.x)
    used: set[int] = set()
    lines: list[TextLine] = []
    for start_index, start in enumerate(remaining):
        if start_index in used:
            continue
        chain = [start]
        used.add(start_index)
        slope = page_slope
        while True:
            last = chain[-1]
            best, best_cost = None, float("inf")
            for i in range(start_index + 1, len(remaining)):
                if i in used:
                    continue
                cand = remaining[i]
                gap = cand.x - last.x2
                if gap > th * 2.5:
                    break  # sorted by x: every later box is further right still
                if gap < -th * 0.5:
                    continue
                # Tilted words have tall boxes that still overlap their neighbours a lot;
                # once the line's slope is known, the prediction tightens the test.
                predicted = last.cy + slope * (cand.cx - last.cx)
                dy = abs(cand.cy - predicted)
                overlap = min(last.y2, cand.y2) - max(last.y, cand.y)
                on_course = dy <= th * 0.6
                overlapping = overlap >= 0.45 * min(last.h, cand.h) and dy <= th * 1.2
                if not (on_course or overlapping):
                    continue
                if not 0.4 < cand.h / max(last.h, 1) < 2.5:
                    continue
                cost = gap + 3 * dy
                if cost < best_cost:
                    best, best_cost = i, cost
            if best is None:
                break
            used.add(best)
            nxt = remaining[best]
            local = (nxt.cy - chain[-1].cy) / max(nxt.cx - chain[-1].cx, 1.0)
            slope = 0.5 * slope + 0.5 * local  # follows a curling line, smooths jitter
            chain.append(nxt)
        lines.append(_fit(chain, th))
    return lines


def _fit(chain: list[Box], th: float) -> TextLine:
    xs = np.array([b.cx for b in chain])
    ys = np.array([b.cy for b in chain])
    span = xs.max() - xs.min() if len(xs) > 1 else 0
    if len(chain) >= 4 and span > th * 15:
        coeffs = np.polyfit(xs, ys, 2)
    elif len(chain) >= 2 and span > 0:
        coeffs = np.polyfit(xs, ys, 1)
    else:
        coeffs = np.array([ys.mean()])
    height = float(np.median([b.h for b in chain]))
    return TextLine(tuple(chain), tuple(float(c) for c in coeffs), height)


def page_is_warped(lines: list[TextLine], min_angle_deg: float = 1.5) -> bool:
    """Whether the long lines of a page tilt or bend enough to break Tesseract's layout.

    Scans tilt well under a degree and bend less than a letter's height over a line; phone
    photos of held or curled pages tilt several degrees or bend by more than two letters.
    """
    long_lines = [ln for ln in lines if len(ln.boxes) >= 4 and ln.x1 - ln.x0 > 15 * ln.height_px]
    if len(long_lines) < 3:
        return False
    angles = np.array([ln.angle_deg for ln in long_lines])
    sagitta = np.array(
        [
            abs(ln.coeffs[0]) * (ln.x1 - ln.x0) ** 2 / 4 / ln.height_px
            if len(ln.coeffs) == 3
            else 0
            for ln in long_lines
        ]
    )
    return float(np.median(np.abs(angles))) > min_angle_deg or float(np.median(sagitta)) > 0.5


def straighten(gray: np.ndarray, line: TextLine, pad: float = 0.5) -> np.ndarray:
    """The line's strip of the image with its centre curve pulled straight."""
    height = round(line.height_px * (1 + 2 * pad))
    margin = round(line.height_px * 0.5)
    x0 = max(0, line.x0 - margin)
    x1 = min(gray.shape[1], line.x1 + margin)
    xs = np.arange(x0, x1, dtype=np.float32)
    centre = line.y_at(np.clip(xs, line.x0, line.x1)).astype(np.float32)
    offsets = np.arange(height, dtype=np.float32) - height / 2
    map_x = np.repeat(xs[None, :], height, axis=0)
    map_y = centre[None, :] + offsets[:, None]
    return cv2.remap(
        gray, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=255
    )


def line_order(lines: list[TextLine]) -> list[TextLine]:
    """Reading order for one column of straightened lines: top to bottom by their left end."""
    return sorted(lines, key=lambda ln: (float(ln.y_at(ln.x0)), ln.x0))
