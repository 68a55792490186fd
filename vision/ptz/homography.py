"""H1 (zoom-0 image to a zoomed view) by SIFT + FLANN + RANSAC, and H2 (a zoomed view to the
fronto-parallel board frame) from the chessboard square nearest the view's centre, found with
Hough lines and refined with Harris corners. Plain functions from arrays to arrays."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from vision.errors import VisionError
from vision.ptz import geometry as g


class CalibrationError(VisionError):
    """The calibration could not be made (board not found, too few matches, no square)."""


@dataclass(frozen=True)
class Features:
    keypoints_px: np.ndarray  # N x 2
    descriptors: np.ndarray  # N x 128 float32


_SIFT: Any = None


def sift_features(gray: np.ndarray, upscale: float = 1.0) -> Features:
    """SIFT keypoints and descriptors; ``upscale`` > 1 finds the small features of a wide view."""
    global _SIFT
    if _SIFT is None:
        _SIFT = cv2.SIFT_create(nfeatures=4000, contrastThreshold=0.02)  # type: ignore[attr-defined]
    img = gray
    if upscale != 1.0:
        img = cv2.resize(gray, None, fx=upscale, fy=upscale, interpolation=cv2.INTER_CUBIC)
    kps, desc = _SIFT.detectAndCompute(img, None)
    if desc is None or not kps:
        return Features(np.zeros((0, 2)), np.zeros((0, 128), np.float32))
    pts = np.array([k.pt for k in kps], dtype=np.float64) / upscale
    return Features(pts, desc.astype(np.float32))


@dataclass(frozen=True)
class MatchResult:
    h: np.ndarray
    inliers: int
    matches: int
    error_px: float  # RMS reprojection error of the RANSAC inliers, in the view's pixels


def match_homography(
    src: Features,
    dst: Features,
    ratio: float = 0.75,
    ransac_px: float = 4.0,
    prior: np.ndarray | None = None,
    prior_tolerance_px: float = 80.0,
) -> MatchResult:
    """Homography src -> dst from FLANN-matched SIFT descriptors (Lowe's ratio test), RANSAC.

    With a ``prior`` (where the camera's commanded pose says src lands in dst), only matches
    within ``prior_tolerance_px`` of it are kept: the board's symbols repeat, and RANSAC can
    otherwise settle on a consistent but wrong set."""
    if len(src.descriptors) < 4 or len(dst.descriptors) < 4:
        raise CalibrationError("too few SIFT features to match the views")
    flann = cv2.FlannBasedMatcher({"algorithm": 1, "trees": 5}, {"checks": 64})
    pairs = flann.knnMatch(src.descriptors, dst.descriptors, k=2)
    good = [p[0] for p in pairs if len(p) == 2 and p[0].distance < ratio * p[1].distance]
    if len(good) < 8:
        raise CalibrationError(f"only {len(good)} SIFT matches between the views (need 8)")
    a = src.keypoints_px[[m.queryIdx for m in good]]
    b = dst.keypoints_px[[m.trainIdx for m in good]]
    if prior is not None:
        near = np.linalg.norm(g.apply_h(prior, a) - b, axis=1) < prior_tolerance_px
        a, b = a[near], b[near]
        if len(a) < 8:
            raise CalibrationError(
                f"only {len(a)} SIFT matches where the camera's pose puts the view (need 8)"
            )
    h, mask = cv2.findHomography(a, b, cv2.RANSAC, ransac_px, maxIters=4000, confidence=0.999)
    if h is None or mask is None or int(mask.sum()) < 8:
        raise CalibrationError("RANSAC found no consistent homography between the views")
    inl = mask.ravel().astype(bool)
    return MatchResult(
        h / h[2, 2], int(inl.sum()), len(good), g.reprojection_error_px(h, a[inl], b[inl])
    )


# --- H2: the square nearest the centre -------------------------------------------------------


def _hough_families(gray: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The view's long straight lines as (rho, theta) split into the board's two directions."""
    edges = cv2.Canny(cv2.GaussianBlur(gray, (5, 5), 0), 40, 120)
    votes = int(min(gray.shape[:2]) * 0.3)
    lines = cv2.HoughLines(edges, 1, math.pi / 360, votes)
    if lines is None or len(lines) < 4:
        raise CalibrationError("no chessboard lines in the zoomed view")
    lines = lines[:, 0, :].astype(np.float64)
    deg = np.degrees(lines[:, 1]) % 180
    hist = np.bincount(np.round(deg).astype(int) % 180, minlength=180).astype(float)
    hist = np.convolve(np.r_[hist[-5:], hist, hist[:5]], np.ones(11), "valid")
    first = int(np.argmax(hist))
    away = np.abs(((np.arange(180) - first + 90) % 180) - 90)
    second = int(np.argmax(np.where(away >= 45, hist, -1)))
    fams = []
    for peak in (first, second):
        diff = ((deg - peak + 90) % 180) - 90
        sel = lines[np.abs(diff) < 12].copy()
        # Put every line of a family on the same side of theta so rho compares.
        flip = (((np.degrees(sel[:, 1]) - peak + 90) % 360) - 90) > 90
        sel[flip, 0] *= -1
        sel[flip, 1] -= math.pi
        fams.append(sel)
    return fams[0], fams[1]


def _nearest_pair(family: np.ndarray, centre: np.ndarray, min_gap_px: float) -> np.ndarray:
    """The family's nearest line on each side of the centre (near-duplicates merged)."""
    d = centre[0] * np.cos(family[:, 1]) + centre[1] * np.sin(family[:, 1]) - family[:, 0]
    order = np.argsort(d)
    merged: list[tuple[float, np.ndarray]] = []
    for i in order:
        if merged and abs(d[i] - merged[-1][0]) < min_gap_px:
            continue
        merged.append((float(d[i]), family[i]))
    neg = [m for m in merged if m[0] < 0]
    pos = [m for m in merged if m[0] >= 0]
    if not neg or not pos:
        raise CalibrationError("the view's centre is not between two chessboard lines")
    return np.array([neg[-1][1], pos[0][1]])


def _intersect(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    m = np.array([[math.cos(a[1]), math.sin(a[1])], [math.cos(b[1]), math.sin(b[1])]])
    return np.linalg.solve(m, np.array([a[0], b[0]]))


def refine_corners_harris(gray: np.ndarray, points: np.ndarray, window_px: int = 9) -> np.ndarray:
    """Move each point to the strongest Harris corner near it, then to sub-pixel accuracy."""
    f = gray.astype(np.float32)
    response = cv2.cornerHarris(f, 5, 3, 0.04)
    out = []
    h, w = gray.shape[:2]
    for x, y in np.asarray(points, dtype=np.float64):
        x0, y0 = round(x), round(y)
        xa, xb = max(0, x0 - window_px), min(w, x0 + window_px + 1)
        ya, yb = max(0, y0 - window_px), min(h, y0 + window_px + 1)
        if xb <= xa or yb <= ya:
            raise CalibrationError("a square vertex lies outside the view")
        patch = response[ya:yb, xa:xb]
        iy, ix = np.unravel_index(int(np.argmax(patch)), patch.shape)
        out.append([xa + ix, ya + iy])
    pts = np.array(out, dtype=np.float32).reshape(-1, 1, 2)
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 40, 0.01)
    cv2.cornerSubPix(gray, pts, (5, 5), (-1, -1), crit)
    return pts.reshape(-1, 2).astype(np.float64)


def centre_square_vertices(gray: np.ndarray, min_square_px: float = 30.0) -> np.ndarray:
    """The four vertices (view pixels) of the chessboard square nearest the view's centre."""
    fam_a, fam_b = _hough_families(gray)
    centre = np.array([gray.shape[1] / 2, gray.shape[0] / 2])
    a = _nearest_pair(fam_a, centre, min_square_px * 0.4)
    b = _nearest_pair(fam_b, centre, min_square_px * 0.4)
    quad = np.array([_intersect(a[i], b[j]) for i, j in ((0, 0), (0, 1), (1, 1), (1, 0))])
    return refine_corners_harris(gray, quad)


def fit_homography_lsq(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """Least-squares (DLT) homography through all point pairs (no outlier rejection)."""
    h, _ = cv2.findHomography(np.asarray(src, np.float64), np.asarray(dst, np.float64), 0)
    if h is None:
        raise CalibrationError("degenerate points: no homography through them")
    return np.asarray(h / h[2, 2])
