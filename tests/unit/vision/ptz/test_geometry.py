from __future__ import annotations

import numpy as np
import pytest

from vision.ptz import geometry as g
from vision.ptz.scene import Scene


def test_turning_camera_views_are_tied_by_k_r_k_inverse() -> None:
    scene = Scene(show_board=False)
    pan0, tilt0 = scene.home_pose()
    table_mm = np.array([[0.0, 0.0], [60.0, 40.0], [-80.0, 90.0], [30.0, -70.0]])
    wide = scene.plane_to_image(pan0, tilt0, 1.0)
    close = scene.plane_to_image(pan0 + 4.0, tilt0 - 3.0, 5.0)
    mount = scene.mount()
    h = g.view_to_view(
        g.intrinsics(1.0),
        g.rotation(pan0, tilt0) @ mount,
        g.intrinsics(5.0),
        g.rotation(pan0 + 4.0, tilt0 - 3.0) @ mount,
    )
    np.testing.assert_allclose(
        g.apply_h(h, g.apply_h(wide, table_mm)), g.apply_h(close, table_mm), atol=1e-6
    )


def test_aim_at_points_the_optical_axis_at_the_direction() -> None:
    d = np.array([0.3, 0.8, -0.5])
    pan, tilt = g.aim_at(d)
    k, r = g.intrinsics(3.0), g.rotation(pan, tilt)
    centre = np.array([g.FRAME_W / 2, g.FRAME_H / 2])
    np.testing.assert_allclose(g.pixel_direction(centre, k, r), d / np.linalg.norm(d), atol=1e-9)


def test_zoom_narrows_the_field_of_view_in_proportion() -> None:
    assert g.intrinsics(4.0)[0, 0] == pytest.approx(4 * g.intrinsics(1.0)[0, 0])


def test_inside_polygon_respects_the_margin() -> None:
    square = g.rect_corners(0, 0, 100, 100)
    assert g.inside_polygon(np.array([[50, 50]]), square, margin_px=10)
    assert not g.inside_polygon(np.array([[95, 50]]), square, margin_px=10)
    assert not g.inside_polygon(np.array([[150, 50]]), square)


def test_reprojection_error_is_the_rms_distance() -> None:
    h = g.translation(3, 4)
    src = np.array([[0.0, 0.0], [10.0, 10.0]])
    assert g.reprojection_error_px(h, src, src) == pytest.approx(5.0)
