from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import SCANS
from vision.image_io import to_gray
from vision.ptz.scene import LIGHTINGS, Scene

PHOTOTEST = SCANS / "phototest.tif"


def _page_pixels(frame: np.ndarray) -> int:
    return int((to_gray(frame) > 170).sum())


def test_frames_are_640_by_480_colour_and_repeatable() -> None:
    scene = Scene.for_page(PHOTOTEST)
    pose = (*scene.home_pose(), 1.0)
    a, b = scene.render(*pose), scene.render(*pose)
    assert a.shape == (480, 640, 3) and a.dtype == np.uint8
    assert np.array_equal(a, b)


def test_zooming_in_makes_the_page_fill_more_of_the_frame() -> None:
    scene = Scene.for_page(PHOTOTEST)
    pan, tilt = scene.home_pose()
    wide, close = scene.render(pan, tilt, 1.0), scene.render(pan, tilt, 3.0)
    assert _page_pixels(close) > 4 * _page_pixels(wide)


def test_each_lighting_changes_the_picture_as_named() -> None:
    frames = {}
    for light in LIGHTINGS:
        scene = Scene.for_page(PHOTOTEST, lighting=light)
        frames[light] = to_gray(scene.render(*scene.home_pose(), 3.0)).astype(float)
    paper = {k: np.percentile(v, 90) for k, v in frames.items()}
    ink = {k: np.percentile(v, 2) for k, v in frames.items()}
    assert paper["bright"] >= paper["even"] and ink["bright"] > ink["even"] + 20  # washed out
    noise = {k: float(np.std(np.diff(v[:40, :80], axis=1))) for k, v in frames.items()}
    assert noise["dim"] > noise["even"]  # the auto-gain lifts the noise
    left, right = frames["gradient"][:, :200].mean(), frames["gradient"][:, -200:].mean()
    assert right > left * 1.3
    shadow_vs_even = frames["shadow"] / np.maximum(frames["even"], 1)
    assert shadow_vs_even.min() < 0.6 < shadow_vs_even.max()


def test_unknown_lighting_is_refused() -> None:
    with pytest.raises(ValueError, match="lighting"):
        Scene(lighting="moonlight")


def test_the_board_has_symbols_on_its_white_squares(board_scene: Scene) -> None:
    frame = to_gray(board_scene.render(*board_scene.home_pose(), 4.0))
    dark = (frame < 90).mean()
    assert 0.3 < dark < 0.7  # half black squares plus printed symbols
