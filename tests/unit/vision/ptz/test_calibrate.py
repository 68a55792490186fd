from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from drivers.ptz.base import PtzLimits
from vision.ptz import geometry as g
from vision.ptz.calibrate import Calibration, find_board
from vision.ptz.homography import CalibrationError
from vision.ptz.scene import Board, Scene


def _true_h1(scene: Scene, calib: Calibration, i: int) -> np.ndarray:
    v = calib.views[i]
    wide = scene.plane_to_image(*calib.home, 1.0)
    return scene.plane_to_image(v.pan_deg, v.tilt_deg, v.zoom) @ np.linalg.inv(wide)


def _true_h2(scene: Scene, calib: Calibration, i: int) -> np.ndarray:
    v = calib.views[i]
    to_view = scene.plane_to_image(v.pan_deg, v.tilt_deg, v.zoom) @ scene.board_to_plane()
    return g.scaling(calib.frame_px_per_mm) @ np.linalg.inv(to_view)


def test_eighteen_views_within_the_cameras_range(calibration: Calibration) -> None:
    assert len(calibration.views) == 18
    limits = PtzLimits()
    for v in calibration.views:
        limits.check(v.pan_deg, v.tilt_deg, v.zoom)
        assert v.zoom > 3  # zoomed in, not another wide view


def test_the_views_cover_the_whole_board(calibration: Calibration) -> None:
    b = calibration.board
    s = calibration.frame_px_per_mm
    outlines = [v.outline_in_frame() for v in calibration.views]
    for x in np.linspace(2, b.width_mm - 2, 15):
        for y in np.linspace(2, b.height_mm - 2, 15):
            p = np.array([[x * s, y * s]])
            assert any(g.inside_polygon(p, o) for o in outlines), (x, y)


def test_h1_and_h2_match_the_true_geometry(board_scene: Scene, calibration: Calibration) -> None:
    inner = g.rect_corners(80, 60, 480, 360)
    for i, v in enumerate(calibration.views):
        # H1 maps zoom-0 pixels into the view: compare where it sends the view's inner part.
        back = np.linalg.inv(_true_h1(board_scene, calibration, i))
        zoom0_pts = g.apply_h(back, inner)
        err_h1 = np.abs(g.apply_h(v.h1, zoom0_pts) - inner).max()
        err_h2 = np.abs(
            g.apply_h(v.h2, inner) - g.apply_h(_true_h2(board_scene, calibration, i), inner)
        ).max()
        assert err_h1 < 6.0, (i, err_h1)  # view pixels
        assert err_h2 < 3.0, (i, err_h2)  # frame pixels (0.3 mm)
        # The closest views share fewer SIFT features with the wide view (13 or more seen);
        # the grid refit, checked above against the true geometry, is what pins H1 down.
        assert v.h2_error_px < 1.0 and v.h1_inliers >= 10


def test_the_board_pose_is_the_scenes(board_scene: Scene, calibration: Calibration) -> None:
    distance = np.linalg.norm(board_scene.camera_centre)  # camera to the board's centre
    # solvePnP gives the distance to the board's top-left corner, a little further.
    assert distance < calibration.board_distance_mm < distance * 1.4
    assert 20 < calibration.board_tilt_deg < 60


def test_save_and_load_round_trip(calibration: Calibration, tmp_path: Path) -> None:
    path = tmp_path / "calib.json"
    calibration.save(path)
    loaded = Calibration.load(path)
    assert len(loaded.views) == 18 and loaded.home == calibration.home
    np.testing.assert_allclose(loaded.views[5].h, calibration.views[5].h)


@pytest.mark.parametrize(
    "content", ["not json", json.dumps({"version": 1}), json.dumps({"version": 99})]
)
def test_a_bad_calibration_file_says_so(tmp_path: Path, content: str) -> None:
    path = tmp_path / "calib.json"
    path.write_text(content)
    with pytest.raises(CalibrationError, match="calibration"):
        Calibration.load(path)


def test_missing_board_is_reported() -> None:
    with pytest.raises(CalibrationError, match="chessboard"):
        find_board(np.full((480, 640), 120, np.uint8), Board())


def test_the_first_versions_grid_still_calibrates(board_scene: Scene) -> None:
    # The 3 x 6 grid of equal cells is kept to measure the fitted layout against.
    from drivers.ptz.virtual import VirtualPtzCamera
    from vision.ptz.calibrate import calibrate

    calib, _ = calibrate(VirtualPtzCamera(board_scene), board_scene.home_pose(), layout="grid")
    assert len(calib.views) == 18 and calib.layout == "grid"
    assert max(v.h2_error_px for v in calib.views) < 1.0
    assert max(v.zoom for v in calib.views) < 5.5  # the grid's cells let it zoom less


def test_an_unknown_layout_is_refused(board_scene: Scene) -> None:
    from drivers.ptz.virtual import VirtualPtzCamera
    from vision.ptz.calibrate import calibrate

    with pytest.raises(ValueError, match="layout"):
        calibrate(VirtualPtzCamera(board_scene), board_scene.home_pose(), layout="spiral")
