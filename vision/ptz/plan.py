"""Where the zoomed views look: a layout of the board matched to the 4:3 frame and the perspective.

The paper only asks for 18 anchor points whose views "together cover the board with generous
overlap". A uniform 3 x 6 grid wastes about half of every frame: its cells are 2:1 on the table
while the frame is 4:3, and the far side is foreshortened. Here the board is cut into rows of
views, far edge first, each row with its own number of views and its own height, so that the
view that sees least detail still sees as much as possible: max-min, over every view, of the
resolution (view pixels per board mm, in whichever board direction has fewer) anywhere on the
view's own area. Neighbouring views overlap by a long word across and a tall word down, so every
word lies wholly inside at least one view; beyond the board's outer edges there is nothing to
overlap with, so only a small margin is kept there, and the views at either end of a row are
given that much more of the board.

Everything is worked out from H0 (board mm -> zoom-0 pixels) and the home pose, as known at
calibration: a view at (pan, tilt, zoom) maps board mm by K(zoom) R R0^T K0^-1 H0; zooming scales
pixel offsets from the principal point, so once a view is aimed, the largest zoom that keeps an
area in the frame, and the resolution that gives, come in closed form.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from vision.ptz import geometry as g
from vision.ptz.homography import CalibrationError

# How much neighbouring views share (mm): across, the longest words of 10-point print
# (~30 mm, "then-four-year-old") less the 2 mm of padding each zoom-0 box already has on both
# sides; down, a 10 mm headline and its padding.
DEFAULT_OVERLAP_MM = (28.0, 14.0)
EDGE_MARGIN_MM = 4.0  # beyond the board's outer edges: a box's padding and the wide view's blur
FRAME_PAD_PX = 2.0  # keep the planned area this far inside the frame
DEFAULT_VIEWS = 18
MAX_ROWS = 6
_ALONG_X = np.array([1.0, 0.0])  # one board mm across
_ALONG_Y = np.array([0.0, 1.0])  # one board mm down


@dataclass(frozen=True)
class PlannedView:
    pan_deg: float
    tilt_deg: float
    zoom: float
    area_mm: tuple[float, float, float, float]  # x0, y0, x1, y1 on the board, overlap included
    px_per_mm: float  # the least resolution over that area, in either board direction

    @property
    def pose(self) -> tuple[float, float, float]:
        return (self.pan_deg, self.tilt_deg, self.zoom)


@dataclass(frozen=True)
class ViewPlan:
    rows: tuple[int, ...]  # views per row, the board's far edge (board y = 0) first
    views: tuple[PlannedView, ...]

    @property
    def px_per_mm(self) -> float:
        """The least resolution of any view over its area: what the plan maximises."""
        return min(v.px_per_mm for v in self.views)


def _rotations(pan_rad: np.ndarray, tilt_rad: np.ndarray) -> np.ndarray:
    """``geometry.rotation`` for arrays of angles (radians): N x 3 x 3."""
    sp, cp, st, ct = np.sin(pan_rad), np.cos(pan_rad), np.sin(tilt_rad), np.cos(tilt_rad)
    zero = np.zeros_like(sp)
    return np.stack(
        [
            np.stack([cp, -sp, zero], axis=-1),
            np.stack([st * sp, st * cp, -ct], axis=-1),
            np.stack([sp * ct, cp * ct, st], axis=-1),
        ],
        axis=-2,
    )


def _aim(directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``geometry.aim_at`` for N x 3 directions: pan and tilt in radians."""
    d = directions / np.linalg.norm(directions, axis=-1, keepdims=True)
    return np.arctan2(d[:, 0], d[:, 1]), np.arcsin(np.clip(d[:, 2], -1.0, 1.0))


class ViewGeometry:
    """Board mm to view pixels for any pose, from H0 and the home pose."""

    def __init__(self, h0: np.ndarray, home: tuple[float, float]) -> None:
        k0 = g.intrinsics(1.0)
        # Board mm to (unnormalised) ray directions in the pan-tilt base's frame.
        self.to_ray = g.rotation(*home).T @ np.linalg.inv(k0) @ np.asarray(h0, dtype=np.float64)
        self.f1_px = float(k0[0, 0])
        self.half_px = np.array(
            [g.FRAME_W / 2 - 1 - FRAME_PAD_PX, g.FRAME_H / 2 - 1 - FRAME_PAD_PX]
        )

    def board_to_view(self, pan_deg: float, tilt_deg: float, zoom: float) -> np.ndarray:
        """The homography from board mm to the pixels of a view at this pose."""
        return g.intrinsics(zoom) @ g.rotation(pan_deg, tilt_deg) @ self.to_ray

    def _offsets(self, rot: np.ndarray, points_mm: np.ndarray) -> np.ndarray:
        """Zoom-1 pixel offsets from the principal point: N rotations, N x M x 2 points."""
        homog = np.concatenate([points_mm, np.ones((*points_mm.shape[:-1], 1))], axis=-1)
        cam = np.einsum("nij,jk,nmk->nmi", rot, self.to_ray, homog)
        return np.asarray(self.f1_px * cam[..., :2] / cam[..., 2:3])

    def fit(self, areas_mm: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """For N areas (x0, y0, x1, y1): the pan and tilt (degrees) and zoom that hold each with
        the largest zoom, and the least resolution (view px per mm) over it."""
        a = np.asarray(areas_mm, dtype=np.float64).reshape(-1, 4)
        x0, y0, x1, y1 = a.T
        corners = np.stack(
            [np.stack(c, axis=-1) for c in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))], axis=1
        )
        homog = np.concatenate([corners, np.ones((*corners.shape[:-1], 1))], axis=-1)
        rays = homog @ self.to_ray.T
        rays /= np.linalg.norm(rays, axis=-1, keepdims=True)
        pan, tilt = _aim(rays.mean(axis=1))
        for _ in range(3):
            # Re-aim at the middle of the area's extent in the view: the far side is drawn
            # smaller, so the area's centre is not the frame's.
            rot = _rotations(pan, tilt)
            q = self._offsets(rot, corners)
            mid = (q.min(axis=1) + q.max(axis=1)) / 2 / self.f1_px
            local = np.concatenate([mid, np.ones((len(a), 1))], axis=1)
            pan, tilt = _aim(np.einsum("nji,nj->ni", rot, local))
        rot = _rotations(pan, tilt)
        reach = np.abs(self._offsets(rot, corners)).max(axis=1)
        zoom = np.minimum((self.half_px / reach).min(axis=1), g.MAX_ZOOM)
        steps = [corners, corners + _ALONG_X, corners + _ALONG_Y]
        step = self._offsets(rot, np.concatenate(steps, axis=1))
        along_x = np.linalg.norm(step[:, 4:8] - step[:, :4], axis=-1).min(axis=1)
        along_y = np.linalg.norm(step[:, 8:] - step[:, :4], axis=-1).min(axis=1)
        # An area wider than the widest view cannot be held at all.
        res = np.where(zoom >= 1.0, zoom * np.minimum(along_x, along_y), 0.0)
        return np.degrees(pan), np.degrees(tilt), zoom, res


def _span(lo: float, hi: float, size: float, overlap: float) -> tuple[float, float]:
    """A cell [lo, hi] of [0, size] grown by half the overlap towards each neighbour and by the
    edge margin at the board's edges."""
    a = EDGE_MARGIN_MM if lo <= 1e-9 else overlap / 2
    b = EDGE_MARGIN_MM if hi >= size - 1e-9 else overlap / 2
    return lo - a, hi + b


def column_cuts(width_mm: float, cols: int, overlap_mm: float) -> list[float]:
    """Where a row's views meet: every view's area (cell plus its margins) equally wide, so the
    two end views, which need no overlap on their outer side, take that much more board."""
    if cols == 1:
        return [0.0, width_mm]
    inner = (width_mm - overlap_mm + 2 * EDGE_MARGIN_MM) / cols
    end = inner + overlap_mm / 2 - EDGE_MARGIN_MM
    return [0.0] + [end + i * inner for i in range(cols - 1)] + [width_mm]


class _Planner:
    def __init__(
        self, geom: ViewGeometry, size_mm: tuple[float, float], overlap_mm: tuple[float, float]
    ) -> None:
        self.geom = geom
        self.w, self.h = size_mm
        self.ox, self.oy = overlap_mm

    def row_areas(self, y0: float, y1: float, cols: int) -> np.ndarray:
        ay0, ay1 = _span(y0, y1, self.h, self.oy)
        cuts = column_cuts(self.w, cols, self.ox)
        spans = [_span(cuts[i], cuts[i + 1], self.w, self.ox) for i in range(cols)]
        return np.array([[sx0, ay0, sx1, ay1] for sx0, sx1 in spans])

    def row_resolution(self, y0: float, y1: float, cols: int) -> float:
        return float(self.geom.fit(self.row_areas(y0, y1, cols))[3].min())

    def layout(self, rows: tuple[int, ...], target: float, steps: int) -> list[float] | None:
        """Row boundaries, far edge first, each row as tall as the target allows; None if the
        rows cannot reach the near edge at that resolution."""
        cuts, y0 = [0.0], 0.0
        for cols in rows:
            if self.row_resolution(y0, self.h, cols) >= target:
                return [*cuts, self.h]
            lo, hi = y0, self.h
            for _ in range(steps):
                mid = (lo + hi) / 2
                if self.row_resolution(y0, mid, cols) >= target:
                    lo = mid
                else:
                    hi = mid
            if lo <= y0:
                return None
            cuts.append(lo)
            y0 = lo
        return None

    def best(
        self, rows: tuple[int, ...], steps: int, bracket: tuple[float, float] = (0.5, 30.0)
    ) -> tuple[float, list[float]] | None:
        """The highest least-resolution this row pattern reaches, and its row boundaries."""
        lo, hi = bracket
        found = None
        for _ in range(steps):
            mid = (lo + hi) / 2
            cuts = self.layout(rows, mid, steps)
            if cuts is not None:
                lo, found = mid, cuts
            else:
                hi = mid
        return (lo, found) if found is not None else None

    def views(self, rows: tuple[int, ...], cuts: list[float]) -> list[PlannedView]:
        out = []
        for i in range(len(cuts) - 1):
            areas = self.row_areas(cuts[i], cuts[i + 1], rows[i])
            pan, tilt, zoom, res = self.geom.fit(areas)
            for j, area in enumerate(areas):
                box = (float(area[0]), float(area[1]), float(area[2]), float(area[3]))
                out.append(
                    PlannedView(float(pan[j]), float(tilt[j]), float(zoom[j]), box, float(res[j]))
                )
        return out


def row_patterns(n_views: int, max_rows: int = MAX_ROWS) -> list[tuple[int, ...]]:
    """Views per row for every row count from 2: as even as the total allows (rows differ by
    at most one view), in every order."""
    out: list[tuple[int, ...]] = []
    for n in range(2, max_rows + 1):
        base, extra = divmod(n_views, n)
        if base < 1:
            continue
        for where in itertools.combinations(range(n), extra):
            out.append(tuple(base + (1 if i in where else 0) for i in range(n)))
    return out


def plan_views(
    h0: np.ndarray,
    home: tuple[float, float],
    size_mm: tuple[float, float],
    n_views: int = DEFAULT_VIEWS,
    overlap_mm: tuple[float, float] = DEFAULT_OVERLAP_MM,
    rows: tuple[int, ...] | None = None,
) -> ViewPlan:
    """The views for the board: of the row patterns (``rows``, or every ``row_patterns``), the
    one whose least-resolved view resolves most; every view zoomed as far as its area allows."""
    if rows is not None and sum(rows) != n_views:
        raise ValueError(f"rows {rows} hold {sum(rows)} views, not {n_views}")
    planner = _Planner(ViewGeometry(h0, home), size_mm, overlap_mm)
    candidates = [rows] if rows is not None else row_patterns(n_views)
    # A coarse search (resolution within ~0.1 px/mm) ranks the patterns; a fine one settles
    # the best few.
    ranked = []
    for pattern in candidates:
        got = planner.best(pattern, steps=8)
        if got is not None:
            ranked.append((got[0], pattern))
    ranked.sort(reverse=True)
    best: tuple[float, tuple[int, ...], list[float]] | None = None
    for res, pattern in ranked[:3]:
        got = planner.best(pattern, steps=14, bracket=(res - 0.2, res + 0.4))
        if got is not None and (best is None or got[0] > best[0]):
            best = (got[0], pattern, got[1])
    if best is None:
        raise CalibrationError(f"no layout of {n_views} zoomed views covers the board")
    _, pattern, cuts = best
    used = pattern[: len(cuts) - 1]
    return ViewPlan(used, tuple(planner.views(used, cuts)))
