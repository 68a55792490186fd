"""Pan-tilt-zoom camera geometry and homography helpers: plain functions from arrays to arrays.

Conventions: the pan-tilt frame is the camera base's frame (world X right, Y forward, Z up); the
camera frame has x right, y down, z along the optical axis. A PTZ camera turns about its optical
centre, so two of its views are tied by x' = K' R' R^T K^-1 x whatever the scene.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

FRAME_W = 640
FRAME_H = 480
# Sony EVI-D100: 65 degrees wide at zoom 1, 10x optical zoom.
WIDE_HFOV_DEG = 65.0
MAX_ZOOM = 10.0


def intrinsics(zoom: float, width: int = FRAME_W, height: int = FRAME_H) -> np.ndarray:
    """K for a magnification ``zoom`` (1 = widest): the focal length grows with the zoom."""
    f_px = (width / 2) / math.tan(math.radians(WIDE_HFOV_DEG) / 2) * zoom
    return np.array([[f_px, 0, width / 2], [0, f_px, height / 2], [0, 0, 1]], dtype=np.float64)


def rotation(pan_deg: float, tilt_deg: float) -> np.ndarray:
    """World-to-camera rotation for a pan (right positive) and tilt (up positive)."""
    pan, tilt = math.radians(pan_deg), math.radians(tilt_deg)
    sp, cp, st, ct = math.sin(pan), math.cos(pan), math.sin(tilt), math.cos(tilt)
    # Rows: right, down (= forward x right), forward; written out, as the view planner calls
    # this thousands of times.
    return np.array(
        [[cp, -sp, 0.0], [st * sp, st * cp, -ct], [sp * ct, cp * ct, st]], dtype=np.float64
    )


def aim_at(direction: np.ndarray) -> tuple[float, float]:
    """Pan and tilt (degrees) that point the optical axis along a world direction."""
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    return math.degrees(math.atan2(d[0], d[1])), math.degrees(math.asin(np.clip(d[2], -1, 1)))


def pixel_direction(pixel: np.ndarray, k: np.ndarray, r: np.ndarray) -> np.ndarray:
    """World direction of the ray through an image pixel of a view with intrinsics K, rotation R."""
    ray = np.linalg.inv(k) @ np.array([pixel[0], pixel[1], 1.0])
    d = r.T @ ray
    return np.asarray(d / np.linalg.norm(d))


def view_to_view(
    k_from: np.ndarray, r_from: np.ndarray, k_to: np.ndarray, r_to: np.ndarray
) -> np.ndarray:
    """The homography K' R' R^T K^-1 taking pixels of one view of a turning camera to another."""
    h = k_to @ r_to @ r_from.T @ np.linalg.inv(k_from)
    return np.asarray(h / h[2, 2])


def plane_to_image(k: np.ndarray, r: np.ndarray, centre_mm: np.ndarray) -> np.ndarray:
    """Homography from table-plane points (X, Y in mm, Z = 0) to image pixels."""
    t = -r @ np.asarray(centre_mm, dtype=np.float64)
    h = k @ np.column_stack([r[:, 0], r[:, 1], t])
    return np.asarray(h / h[2, 2])


def apply_h(h: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Map N x 2 points through a 3 x 3 homography."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    homog = np.column_stack([pts, np.ones(len(pts))]) @ np.asarray(h, dtype=np.float64).T
    return np.asarray(homog[:, :2] / homog[:, 2:3])


def translation(dx: float, dy: float) -> np.ndarray:
    return np.array([[1, 0, dx], [0, 1, dy], [0, 0, 1]], dtype=np.float64)


def scaling(s: float) -> np.ndarray:
    return np.array([[s, 0, 0], [0, s, 0], [0, 0, 1]], dtype=np.float64)


def reprojection_error_px(h: np.ndarray, src: np.ndarray, dst: np.ndarray) -> float:
    """Root-mean-square distance between H(src) and dst, in destination pixels."""
    if len(src) == 0:
        return float("nan")
    diff = apply_h(h, src) - np.asarray(dst, dtype=np.float64).reshape(-1, 2)
    return float(np.sqrt(np.mean(np.sum(diff**2, axis=1))))


def rect_corners(x: float, y: float, w: float, h: float) -> np.ndarray:
    return np.array([[x, y], [x + w, y], [x + w, y + h], [x, y + h]], dtype=np.float64)


def inside_polygon(points: np.ndarray, polygon: np.ndarray, margin_px: float = 0.0) -> bool:
    """Whether every point lies inside a convex polygon, at least ``margin_px`` from its edges."""
    poly = np.asarray(polygon, dtype=np.float32).reshape(-1, 1, 2)
    for p in np.asarray(points, dtype=np.float64).reshape(-1, 2):
        if cv2.pointPolygonTest(poly, (float(p[0]), float(p[1])), True) < margin_px:
            return False
    return True


def frame_outline(width: int = FRAME_W, height: int = FRAME_H) -> np.ndarray:
    return rect_corners(0, 0, width - 1, height - 1)
