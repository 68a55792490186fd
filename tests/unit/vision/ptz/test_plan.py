from __future__ import annotations

import math

import numpy as np
import pytest

from drivers.ptz.base import PtzLimits
from vision.ptz import geometry as g
from vision.ptz.calibrate import grid_poses
from vision.ptz.plan import (
    DEFAULT_OVERLAP_MM,
    ViewGeometry,
    ViewPlan,
    _rotations,
    column_cuts,
    plan_views,
    row_patterns,
)
from vision.ptz.scene import Scene

BOARD_MM = (286.0, 286.0)


@pytest.fixture(scope="module")
def scene() -> Scene:
    return Scene(show_board=False)


@pytest.fixture(scope="module")
def h0(scene: Scene) -> np.ndarray:
    # The scene's true board mm -> zoom-0 pixels, not one estimated from a frame.
    return scene.plane_to_image(*scene.home_pose(), 1.0) @ scene.board_to_plane()


@pytest.fixture(scope="module")
def plan(scene: Scene, h0: np.ndarray) -> ViewPlan:
    return plan_views(h0, scene.home_pose(), BOARD_MM)


def _board_to_view(scene: Scene, pose: tuple[float, float, float]) -> np.ndarray:
    return scene.plane_to_image(*pose) @ scene.board_to_plane()


def _true_least_resolution(
    scene: Scene, pose: tuple[float, float, float], area: tuple[float, float, float, float]
) -> float:
    """View px per board mm at the area's corners, the poorer board direction, from the
    scene's own projection."""
    h = _board_to_view(scene, pose)
    x0, y0, x1, y1 = area
    worst = math.inf
    for p in g.rect_corners(x0, y0, x1 - x0, y1 - y0):
        q = g.apply_h(h, np.array([p, p + np.array([1.0, 0.0]), p + np.array([0.0, 1.0])]))
        worst = min(worst, np.linalg.norm(q[1] - q[0]), np.linalg.norm(q[2] - q[0]))
    return float(worst)


def test_eighteen_views_within_the_cameras_range(plan: ViewPlan) -> None:
    assert len(plan.views) == 18 and sum(plan.rows) == 18
    limits = PtzLimits()
    for v in plan.views:
        limits.check(v.pan_deg, v.tilt_deg, v.zoom)


def test_every_planned_area_is_in_its_frame(scene: Scene, plan: ViewPlan) -> None:
    # Checked through the scene's projection, not the planner's own arithmetic.
    for v in plan.views:
        x0, y0, x1, y1 = v.area_mm
        px = g.apply_h(_board_to_view(scene, v.pose), g.rect_corners(x0, y0, x1 - x0, y1 - y0))
        assert g.inside_polygon(px, g.frame_outline(), margin_px=1.0), v
        # ...and zoomed in as far as that allows: a little more and it leaves the frame.
        closer = (v.pan_deg, v.tilt_deg, v.zoom * 1.03)
        px = g.apply_h(_board_to_view(scene, closer), g.rect_corners(x0, y0, x1 - x0, y1 - y0))
        assert not g.inside_polygon(px, g.frame_outline()), v


def test_any_long_word_anywhere_on_the_board_lies_wholly_in_one_view(
    scene: Scene, plan: ViewPlan
) -> None:
    word_w, word_h = DEFAULT_OVERLAP_MM
    homs = [_board_to_view(scene, v.pose) for v in plan.views]
    for x in np.linspace(0, BOARD_MM[0] - word_w, 23):
        for y in np.linspace(0, BOARD_MM[1] - word_h, 23):
            word = g.rect_corners(x, y, word_w, word_h)
            assert any(g.inside_polygon(g.apply_h(h, word), g.frame_outline()) for h in homs), (
                x,
                y,
            )


def test_the_planned_resolution_is_the_true_one(scene: Scene, plan: ViewPlan) -> None:
    for v in plan.views:
        assert _true_least_resolution(scene, v.pose, v.area_mm) == pytest.approx(
            v.px_per_mm, rel=1e-3
        )


def test_fitted_views_resolve_a_third_more_than_the_grid(
    scene: Scene, h0: np.ndarray, plan: ViewPlan
) -> None:
    grid = grid_poses(h0, scene.home_pose(), scene.board)
    cols, rows = 3, 6
    cw, ch = BOARD_MM[0] / cols, BOARD_MM[1] / rows
    # Each grid view over its own cell (no margin): the least detail any of them sees.
    grid_least = min(
        _true_least_resolution(scene, pose, (c * cw, r * ch, (c + 1) * cw, (r + 1) * ch))
        for (r, c), pose in zip(
            [(r, c) for r in range(rows) for c in range(cols)], grid, strict=True
        )
    )
    assert plan.px_per_mm > 1.3 * grid_least, (plan.px_per_mm, grid_least)
    assert plan.px_per_mm > 4.5


def test_the_views_are_balanced(plan: ViewPlan) -> None:
    # Max-min: no view is much poorer than another (the last row takes the leftover).
    res = [v.px_per_mm for v in plan.views]
    assert min(res) > 0.9 * float(np.median(res))


def test_the_row_ends_take_more_board() -> None:
    cuts = column_cuts(286.0, 4, 28.0)
    widths = np.diff(cuts)
    assert cuts[0] == 0.0 and cuts[-1] == pytest.approx(286.0)
    assert widths[0] == pytest.approx(widths[-1]) and widths[0] > widths[1]
    assert widths[1] == pytest.approx(widths[2])
    # Each area (cell plus margins) is as wide as the next.
    assert widths[0] + 4.0 + 14.0 == pytest.approx(widths[1] + 28.0)


def test_row_patterns_share_the_views_evenly() -> None:
    patterns = row_patterns(18, max_rows=6)
    assert (6, 6, 6) in patterns and (5, 5, 4, 4) in patterns and (3,) * 6 in patterns
    assert all(sum(p) == 18 and max(p) - min(p) <= 1 for p in patterns)


def test_a_row_pattern_must_hold_the_views(scene: Scene, h0: np.ndarray) -> None:
    with pytest.raises(ValueError, match="views"):
        plan_views(h0, scene.home_pose(), BOARD_MM, rows=(5, 5, 5))


def test_batched_rotations_are_the_geometrys(scene: Scene, h0: np.ndarray) -> None:
    pans, tilts = np.array([-20.0, 0.0, 13.5]), np.array([8.0, -3.0, 24.0])
    rots = _rotations(np.radians(pans), np.radians(tilts))
    for r, pan, tilt in zip(rots, pans, tilts, strict=True):
        np.testing.assert_allclose(r, g.rotation(pan, tilt), atol=1e-12)
    geom = ViewGeometry(h0, scene.home_pose())
    pose = (4.0, 6.0, 5.0)
    board_to_view = geom.board_to_view(*pose)
    np.testing.assert_allclose(
        g.apply_h(board_to_view, np.array([[10.0, 20.0], [200.0, 250.0]])),
        g.apply_h(_board_to_view(scene, pose), np.array([[10.0, 20.0], [200.0, 250.0]])),
        atol=1e-6,
    )


def test_a_board_too_large_for_the_views_is_a_calibration_error(
    scene: Scene, h0: np.ndarray
) -> None:
    from vision.ptz.homography import CalibrationError

    # Two views for a board 4 m across: even the widest view holds less than a row's cell.
    with pytest.raises(CalibrationError, match="covers the board"):
        plan_views(h0, scene.home_pose(), (4000.0, 4000.0), n_views=2)
