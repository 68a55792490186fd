"""Offline calibration on the symbol chessboard: board pose, 18 anchor poses, H1 and H2 per view."""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import cv2
import numpy as np

from vision.image_io import to_gray
from vision.ptz import geometry as g
from vision.ptz.homography import (
    CalibrationError,
    Features,
    centre_square_vertices,
    fit_homography_lsq,
    match_homography,
    sift_features,
)
from vision.ptz.plan import DEFAULT_VIEWS, plan_views
from vision.ptz.scene import Board

CALIBRATION_VERSION = 1
# The corrected board frame (and so the layout Tesseract reads) at 300 dpi: Tesseract's layout
# analysis works in pixels, and at 10 px/mm it read a multi-column page's blocks out of order.
FRAME_PX_PER_MM = 300 / 25.4


class FrameSource(Protocol):
    """Anything that can aim a PTZ camera and return the frame it then sees."""

    def capture_at(self, pan_deg: float, tilt_deg: float, zoom: float) -> np.ndarray: ...


@dataclass
class ViewCalibration:
    pan_deg: float
    tilt_deg: float
    zoom: float
    h1: np.ndarray  # zoom-0 pixels -> this view's pixels
    h2: np.ndarray  # this view's pixels -> board frame pixels
    h1_inliers: int
    h1_error_px: float
    h2_error_px: float  # RMS distance of the view's other grid corners from where H2 puts them
    square: tuple[int, int]
    sift_error_px: float = float("nan")  # RMS error of the SIFT + RANSAC inliers
    grid_corners: int = 0  # grid corners H2 and the refined H1 were fitted on

    @property
    def h(self) -> np.ndarray:
        """H = H2 . H1: zoom-0 pixels straight to the corrected board frame."""
        return self.h2 @ self.h1

    def outline_in_frame(self) -> np.ndarray:
        return g.apply_h(self.h2, g.frame_outline())


@dataclass
class Calibration:
    board: Board
    home: tuple[float, float]
    frame_px_per_mm: float
    h0: np.ndarray  # board mm -> zoom-0 pixels
    h0_error_px: float
    board_distance_mm: float
    board_tilt_deg: float
    views: list[ViewCalibration] = field(default_factory=list)
    duration_s: float = 0.0
    layout: str = "fitted"  # how the views were laid out over the board (see anchor_poses)

    def board_mm_to_frame(self) -> np.ndarray:
        return g.scaling(self.frame_px_per_mm)

    def to_json(self) -> dict[str, object]:
        b = self.board
        return {
            "version": CALIBRATION_VERSION,
            "board": {"cols": b.cols, "rows": b.rows, "square_mm": b.square_mm, "seed": b.seed},
            "home": list(self.home),
            "frame_px_per_mm": self.frame_px_per_mm,
            "h0": self.h0.tolist(),
            "h0_error_px": self.h0_error_px,
            "board_distance_mm": self.board_distance_mm,
            "board_tilt_deg": self.board_tilt_deg,
            "duration_s": self.duration_s,
            "layout": self.layout,
            "views": [
                {
                    "pan_deg": v.pan_deg,
                    "tilt_deg": v.tilt_deg,
                    "zoom": v.zoom,
                    "h1": v.h1.tolist(),
                    "h2": v.h2.tolist(),
                    "h1_inliers": v.h1_inliers,
                    "h1_error_px": v.h1_error_px,
                    "h2_error_px": v.h2_error_px,
                    "square": list(v.square),
                    "sift_error_px": v.sift_error_px,
                    "grid_corners": v.grid_corners,
                }
                for v in self.views
            ],
        }

    def save(self, path: str | os.PathLike[str]) -> None:
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        tmp = p.with_suffix(p.suffix + ".tmp")
        tmp.write_text(json.dumps(self.to_json(), indent=1))
        os.replace(tmp, p)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Calibration:
        p = Path(path)
        try:
            doc = json.loads(p.read_text())
        except FileNotFoundError as exc:
            raise CalibrationError(f"no calibration file {p}") from exc
        except (OSError, ValueError) as exc:
            raise CalibrationError(f"{p} is not a calibration file: {exc}") from exc
        try:
            if doc.get("version") != CALIBRATION_VERSION:
                raise CalibrationError(f"{p}: unsupported calibration version {doc.get('version')}")
            views = [
                ViewCalibration(
                    float(v["pan_deg"]),
                    float(v["tilt_deg"]),
                    float(v["zoom"]),
                    _mat(v["h1"]),
                    _mat(v["h2"]),
                    int(v["h1_inliers"]),
                    float(v["h1_error_px"]),
                    float(v["h2_error_px"]),
                    (int(v["square"][0]), int(v["square"][1])),
                    float(v.get("sift_error_px", "nan")),
                    int(v.get("grid_corners", 0)),
                )
                for v in doc["views"]
            ]
            return cls(
                Board(**doc["board"]),
                (float(doc["home"][0]), float(doc["home"][1])),
                float(doc["frame_px_per_mm"]),
                _mat(doc["h0"]),
                float(doc["h0_error_px"]),
                float(doc["board_distance_mm"]),
                float(doc["board_tilt_deg"]),
                views,
                float(doc.get("duration_s", 0.0)),
                # Files written before the fitted layout came from the grid.
                str(doc.get("layout", "grid")),
            )
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise CalibrationError(f"{p} is not a calibration file: bad field {exc}") from exc


def _mat(v: object) -> np.ndarray:
    m = np.array(v, dtype=np.float64)
    if m.shape != (3, 3) or not np.all(np.isfinite(m)):
        raise ValueError("a homography must be a finite 3 x 3 matrix")
    return m


# --- the steps -------------------------------------------------------------------------------


def find_board(gray: np.ndarray, board: Board) -> tuple[np.ndarray, np.ndarray]:
    """Inner chessboard corners in the zoom-0 image and their board mm, far-left first."""
    pattern = (board.cols - 1, board.rows - 1)
    flags = cv2.CALIB_CB_EXHAUSTIVE | cv2.CALIB_CB_ACCURACY | cv2.CALIB_CB_NORMALIZE_IMAGE
    found, corners = cv2.findChessboardCornersSB(gray, pattern, flags=flags)
    if not found:
        raise CalibrationError("the chessboard is not visible in the zoom-0 image")
    grid = corners.reshape(pattern[1], pattern[0], 2).astype(np.float64)
    # Undo OpenCV's choice of start corner: rows run down the image, columns to the right.
    for _ in range(4):
        right = grid[0, -1] - grid[0, 0]
        down = grid[-1, 0] - grid[0, 0]
        if right[0] > abs(right[1]) and down[1] > abs(down[0]):
            break
        grid = np.rot90(grid) if grid.shape[0] == grid.shape[1] else grid[::-1, ::-1]
    else:
        raise CalibrationError("cannot orient the chessboard in the zoom-0 image")
    s = board.square_mm
    mm = np.array(
        [[(c + 1) * s, (r + 1) * s] for r in range(grid.shape[0]) for c in range(grid.shape[1])]
    )
    return grid.reshape(-1, 2), mm


LAYOUTS = ("fitted", "grid")


def anchor_poses(
    h0: np.ndarray,
    home: tuple[float, float],
    board: Board,
    layout: str = "fitted",
    n_views: int = DEFAULT_VIEWS,
) -> list[tuple[float, float, float]]:
    """Pan, tilt and zoom of the anchored views, the board's far edge first.

    ``fitted`` (the default): rows of views matched to the 4:3 frame and the perspective
    (``vision.ptz.plan``). ``grid``: the first version's 3 x 6 grid of equal cells, each view
    zoomed until its cell and a 30 % margin fit; kept to measure the difference."""
    if layout == "grid":
        if n_views != 18:
            raise ValueError("the grid layout has 3 x 6 = 18 views")
        return grid_poses(h0, home, board)
    if layout != "fitted":
        raise ValueError(f"unknown view layout {layout!r}; choose from {', '.join(LAYOUTS)}")
    plan = plan_views(h0, home, (board.width_mm, board.height_mm), n_views)
    return [(v.pan_deg, v.tilt_deg, round(v.zoom, 3)) for v in plan.views]


def grid_poses(
    h0: np.ndarray,
    home: tuple[float, float],
    board: Board,
    grid: tuple[int, int] = (3, 6),
    overlap: float = 1.3,
) -> list[tuple[float, float, float]]:
    """One view per grid cell, each seeing its cell and a margin of ``overlap`` around it,
    zoomed in as far as that allows."""
    k0, r0 = g.intrinsics(1.0), g.rotation(*home)
    cols, rows = grid
    cw, ch = board.width_mm / cols, board.height_mm / rows
    poses = []
    for row in range(rows):
        for col in range(cols):
            cx, cy = (col + 0.5) * cw, (row + 0.5) * ch
            centre_px = g.apply_h(h0, np.array([[cx, cy]]))[0]
            pan, tilt = g.aim_at(g.pixel_direction(centre_px, k0, r0))
            cell = g.rect_corners(
                cx - cw * overlap / 2, cy - ch * overlap / 2, cw * overlap, ch * overlap
            )
            cell_px = g.apply_h(h0, cell)
            lo, hi = 1.0, g.MAX_ZOOM
            for _ in range(30):
                mid = (lo + hi) / 2
                h = g.view_to_view(k0, r0, g.intrinsics(mid), g.rotation(pan, tilt))
                if g.inside_polygon(g.apply_h(h, cell_px), g.frame_outline()):
                    lo = mid
                else:
                    hi = mid
            poses.append((pan, tilt, round(lo, 3)))
    return poses


def board_square_of(point_mm: np.ndarray, board: Board) -> tuple[int, int]:
    col = math.floor(point_mm[0] / board.square_mm)
    row = math.floor(point_mm[1] / board.square_mm)
    if not (0 <= col < board.cols and 0 <= row < board.rows):
        raise CalibrationError("the zoomed view's centre square is off the board")
    return col, row


def calibrate_view(
    view_gray: np.ndarray,
    zoom0_features: Features,
    h0: np.ndarray,
    board: Board,
    frame_px_per_mm: float,
    pose: tuple[float, float, float],
    refine: bool = True,
    home: tuple[float, float] | None = None,
) -> ViewCalibration:
    """H1 by SIFT + FLANN + RANSAC, H2 from the centre square's four vertices; with ``refine``
    both are then refitted on every chessboard corner the view shows."""
    view_features = sift_features(view_gray)
    prior = None
    if home is not None:
        # Where the commanded pan, tilt and zoom put the zoom-0 frame in this view.
        prior = g.view_to_view(
            g.intrinsics(1.0), g.rotation(*home), g.intrinsics(pose[2]), g.rotation(*pose[:2])
        )
    m = match_homography(zoom0_features, view_features, prior=prior)
    h1 = m.h
    vertices = centre_square_vertices(view_gray)
    # Which board square is it, and which of its corners is which: ask the zoom-0 image.
    to_board = np.linalg.inv(h0) @ np.linalg.inv(h1)
    vertices_mm = g.apply_h(to_board, vertices)
    col, row = board_square_of(vertices_mm.mean(axis=0), board)
    corners_mm = board.square_corners_mm(col, row)
    order = [int(np.argmin(np.linalg.norm(vertices_mm - c, axis=1))) for c in corners_mm]
    if len(set(order)) != 4:
        raise CalibrationError("the centre square's vertices do not match the board")
    if np.max(np.linalg.norm(vertices_mm[order] - corners_mm, axis=1)) > board.square_mm * 0.35:
        raise CalibrationError("the square found in the zoomed view is not a board square")
    h2_four = fit_homography_lsq(vertices[order], corners_mm * frame_px_per_mm)
    if refine:
        h2, h2_err, view_px, mm = refine_h2(view_gray, h2_four, board, frame_px_per_mm)
    else:
        h2, (view_px, mm) = (
            h2_four,
            grid_correspondences(view_gray, h2_four, board, frame_px_per_mm),
        )
        h2_err = g.reprojection_error_px(h2, view_px, mm * frame_px_per_mm)
    h1_err = m.error_px
    if refine and len(view_px) >= 8:
        # The same grid corners seen in zoom-0 (through H0) pin H1 down where SIFT, working on
        # the wide view's few-pixel symbols, is loose far from its matches.
        h1 = fit_homography_lsq(g.apply_h(h0, mm), view_px)
        h1_err = g.reprojection_error_px(h1, g.apply_h(h0, mm), view_px)
    return ViewCalibration(
        pose[0],
        pose[1],
        pose[2],
        h1,
        h2,
        m.inliers,
        h1_err,
        h2_err,
        (col, row),
        m.error_px,
        len(view_px),
    )


def grid_correspondences(
    view_gray: np.ndarray, h2: np.ndarray, board: Board, frame_px_per_mm: float
) -> tuple[np.ndarray, np.ndarray]:
    """The view's Harris corners that H2 puts near a grid corner, and those corners' board mm."""
    pts = cv2.goodFeaturesToTrack(view_gray, 300, 0.03, 15, useHarrisDetector=True)
    if pts is None:
        return np.zeros((0, 2)), np.zeros((0, 2))
    pts = pts.astype(np.float32)
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 40, 0.01)
    cv2.cornerSubPix(view_gray, pts, (5, 5), (-1, -1), crit)
    view_px = pts.reshape(-1, 2).astype(np.float64)
    mm = g.apply_h(h2, view_px) / frame_px_per_mm
    s = board.square_mm
    nearest = np.round(mm / s) * s
    err_mm = np.linalg.norm(mm - nearest, axis=1)
    keep = (nearest[:, 0] > 0) & (nearest[:, 0] < board.width_mm)
    keep &= (nearest[:, 1] > 0) & (nearest[:, 1] < board.height_mm)
    keep &= err_mm < s * 0.12  # symbol corners stay off the squares' rims
    return view_px[keep], nearest[keep]


def refine_h2(
    view_gray: np.ndarray, h2: np.ndarray, board: Board, frame_px_per_mm: float
) -> tuple[np.ndarray, float, np.ndarray, np.ndarray]:
    """H2 refitted (least squares) on every grid corner the view shows, starting from the four
    vertices' fit; returns H2, its RMS error in frame pixels and the correspondences."""
    centre = np.array([view_gray.shape[1] / 2, view_gray.shape[0] / 2])
    view_px, mm = np.zeros((0, 2)), np.zeros((0, 2))
    # Grow outwards from the centre square: the four-vertex fit is only good near it.
    for radius_px in (150, 230, 320, 420):
        all_px, all_mm = grid_correspondences(view_gray, h2, board, frame_px_per_mm)
        near = np.linalg.norm(all_px - centre, axis=1) < radius_px
        if near.sum() < 8:
            continue
        cand, ok = cv2.findHomography(all_px[near], all_mm[near] * frame_px_per_mm, cv2.RANSAC, 3.0)
        if cand is None or ok is None or ok.sum() < 8:
            continue
        inl = ok.ravel().astype(bool)
        view_px, mm = all_px[near][inl], all_mm[near][inl]
        h2 = fit_homography_lsq(view_px, mm * frame_px_per_mm)
    err = g.reprojection_error_px(h2, view_px, mm * frame_px_per_mm)
    return h2, err, view_px, mm


def calibrate(
    source: FrameSource,
    home: tuple[float, float],
    board: Board | None = None,
    frame_px_per_mm: float = FRAME_PX_PER_MM,
    refine: bool = True,
    layout: str = "fitted",
) -> tuple[Calibration, list[np.ndarray]]:
    """The whole calibration with a camera: zoom-0 image, board pose, the anchored views aimed
    and taken, H1 and H2 for each. Returns the calibration and the frames it used."""
    t0 = time.perf_counter()
    board = board or Board()
    zoom0 = source.capture_at(home[0], home[1], 1.0)
    h0, _ = board_homography(to_gray(zoom0), board)
    poses = anchor_poses(h0, home, board, layout)
    frames = [source.capture_at(*pose) for pose in poses]
    calib = calibrate_frames(
        zoom0, list(zip(poses, frames, strict=True)), home, board, frame_px_per_mm, refine, layout
    )
    calib.duration_s = time.perf_counter() - t0
    return calib, [zoom0, *frames]


def board_homography(zoom0_gray: np.ndarray, board: Board) -> tuple[np.ndarray, float]:
    """H0 (board mm to zoom-0 pixels) from the chessboard's inner corners, and its RMS error."""
    corners_px, corners_mm = find_board(zoom0_gray, board)
    h0 = fit_homography_lsq(corners_mm, corners_px)
    return h0, g.reprojection_error_px(h0, corners_mm, corners_px)


def calibrate_frames(
    zoom0: np.ndarray,
    views: list[tuple[tuple[float, float, float], np.ndarray]],
    home: tuple[float, float],
    board: Board | None = None,
    frame_px_per_mm: float = FRAME_PX_PER_MM,
    refine: bool = True,
    layout: str = "fitted",
) -> Calibration:
    """Calibration from frames already taken: the zoom-0 frame and each view with its pose
    (``layout`` only records how those poses were chosen)."""
    t0 = time.perf_counter()
    board = board or Board()
    gray0 = to_gray(zoom0)
    corners_px, corners_mm = find_board(gray0, board)
    h0 = fit_homography_lsq(corners_mm, corners_px)
    h0_err = g.reprojection_error_px(h0, corners_mm, corners_px)
    obj = np.column_stack([corners_mm, np.zeros(len(corners_mm))]).astype(np.float32)
    ok, rvec, tvec = cv2.solvePnP(obj, corners_px.astype(np.float32), g.intrinsics(1.0), None)
    if not ok:
        raise CalibrationError("cannot solve the chessboard's pose")
    rot, _ = cv2.Rodrigues(rvec)
    tilt_deg = math.degrees(math.acos(abs(float(rot[2, 2]))))
    zoom0_features = sift_features(gray0, upscale=2.0)
    calibrated = []
    for i, (pose, frame) in enumerate(views):
        try:
            calibrated.append(
                calibrate_view(
                    to_gray(frame), zoom0_features, h0, board, frame_px_per_mm, pose, refine, home
                )
            )
        except CalibrationError as exc:
            raise CalibrationError(f"view {i + 1} of {len(views)}: {exc}") from exc
    return Calibration(
        board,
        home,
        frame_px_per_mm,
        h0,
        h0_err,
        float(np.linalg.norm(tvec)),
        tilt_deg,
        calibrated,
        time.perf_counter() - t0,
        layout,
    )
