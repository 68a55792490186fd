from __future__ import annotations

import cv2
import numpy as np
import pytest

from vision.ptz import geometry as g
from vision.ptz.homography import (
    CalibrationError,
    centre_square_vertices,
    match_homography,
    sift_features,
)
from vision.ptz.scene import Board, render_board_texture


def _board_view(h_tex_to_view: np.ndarray) -> np.ndarray:
    tex = render_board_texture(Board(cols=7, rows=7, square_mm=20), px_per_mm=5)
    return cv2.warpPerspective(tex, h_tex_to_view, (640, 480), borderValue=110)


def test_centre_square_vertices_are_found_under_perspective() -> None:
    # A 700 px board seen obliquely; the square under the centre is known from the texture.
    src = g.rect_corners(0, 0, 700, 700)
    dst = np.array([[60, 10], [600, 40], [640, 470], [-20, 440]], dtype=np.float64)
    h = cv2.getPerspectiveTransform(src.astype(np.float32), dst.astype(np.float32))
    view = _board_view(h)
    found = centre_square_vertices(view)
    centre_tex = g.apply_h(np.linalg.inv(h), np.array([[320.0, 240.0]]))[0]
    col, row = np.floor(centre_tex / 100).astype(int)
    truth = g.apply_h(h, g.rect_corners(col * 100, row * 100, 100, 100))
    for p in found:
        assert np.min(np.linalg.norm(truth - p, axis=1)) < 1.5


def test_no_square_in_a_blank_view() -> None:
    with pytest.raises(CalibrationError):
        centre_square_vertices(np.full((480, 640), 200, np.uint8))


def test_sift_flann_ransac_recovers_a_known_homography() -> None:
    wide = _board_view(np.array([[0.5, 0.05, 60], [-0.03, 0.5, 30], [0, 0, 1]], dtype=float))
    zoom = np.array([[2.2, 0.1, -300], [-0.05, 2.1, -150], [0, 0, 1]], dtype=float)
    close = cv2.warpPerspective(wide, zoom, (640, 480))
    m = match_homography(sift_features(wide, upscale=2.0), sift_features(close))
    pts = g.rect_corners(200, 120, 100, 80)
    assert np.abs(g.apply_h(m.h, pts) - g.apply_h(zoom, pts)).max() < 3.0
    assert m.inliers >= 20


def test_featureless_views_do_not_match() -> None:
    flat = np.full((480, 640), 128, np.uint8)
    with pytest.raises(CalibrationError):
        match_homography(sift_features(flat), sift_features(flat))
