"""Locating close views on a real page: accuracy, robustness, and refusing what is not there."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from tests.conftest import SCANS
from vision.image_io import load_image
from vision.localise import Localiser
from vision.page_model import PageModel
from vision.synth.render import CloseViewRenderer, RenderSettings
from vision.synth.trajectory import Pose


def _view(
    page: np.ndarray, model: PageModel, pose: Pose, **settings: object
) -> tuple[np.ndarray, CloseViewRenderer]:
    renderer = CloseViewRenderer(page, model.text_height_px, RenderSettings(**settings))  # type: ignore[arg-type]
    return renderer.render(pose, 1.0, (0.0, 0.0)), renderer


def _error_px(model: PageModel, page: np.ndarray, pose: Pose, **settings: object) -> float:
    image, renderer = _view(page, model, pose, **settings)
    location = Localiser(model).locate(image)
    assert location is not None, f"not located at {pose}"
    x, y = location.to_page(*renderer.reading_point)
    return math.hypot(x - pose.x, y - pose.y)


def _on_word(model: PageModel, text: str, angle: float = 0.0, height: float = 1.0) -> Pose:
    w = next(w for w in model.words if w.text == text)
    return Pose(w.box.cx, w.box.cy, angle, height, "read", w.line, None)


@pytest.mark.parametrize("angle", [-20.0, 0.0, 20.0])
@pytest.mark.parametrize("height", [0.7, 1.0, 1.3])
def test_a_close_view_is_placed_within_two_pixels(
    phototest_page: np.ndarray, phototest_model: PageModel, angle: float, height: float
) -> None:
    pose = _on_word(phototest_model, "format.", angle, height)
    assert _error_px(phototest_model, phototest_page, pose) < 2.0


def test_light_shadow_and_blur_do_not_stop_it(
    phototest_page: np.ndarray, phototest_model: PageModel
) -> None:
    pose = _on_word(phototest_model, "works", 12.0, 1.1)
    renderer = CloseViewRenderer(phototest_page, phototest_model.text_height_px, RenderSettings())
    # fast sideways motion: a 9-pixel smear, plus the finger's shadow and changing light
    image = renderer.render(pose, 7.0, (750.0, 0.0))
    loc = Localiser(phototest_model).locate(image)
    assert loc is not None
    x, y = loc.to_page(*renderer.reading_point)
    assert math.hypot(x - pose.x, y - pose.y) < 3.0


def test_tracking_follows_a_moving_finger_frame_to_frame(
    phototest_page: np.ndarray, phototest_model: PageModel
) -> None:
    m = phototest_model
    line = m.lines[1]
    first, last = m.words[line.word_ids[0]].box, m.words[line.word_ids[-1]].box
    renderer = CloseViewRenderer(phototest_page, m.text_height_px, RenderSettings())
    localiser = Localiser(m)
    methods = []
    for x in np.linspace(first.cx, last.cx, 40):
        pose = Pose(float(x), line.centre_y(float(x)), 5.0, 1.0, "read", line.index, None)
        loc = localiser.locate(renderer.render(pose, 0.0, (0.0, 0.0)))
        assert loc is not None
        px, py = loc.to_page(*renderer.reading_point)
        assert math.hypot(px - pose.x, py - pose.y) < 2.0
        methods.append(loc.method)
    assert methods[0] == "relocalise"
    assert methods[1:].count("track") == len(methods) - 1  # one search, then tracking only


def test_blank_paper_and_another_page_are_not_placed(phototest_model: PageModel) -> None:
    localiser = Localiser(phototest_model)
    blank = np.full((240, 320, 3), 200, np.uint8)
    assert localiser.locate(blank) is None
    other = load_image(SCANS / "8087_054.3B.tif")
    crop = cv2.resize(other[1000:1240, 600:920], (320, 240))
    for _ in range(4):  # several tries (the whole-page search runs every other lost frame)
        assert localiser.locate(crop) is None


def test_a_lost_track_is_found_again_after_a_jump(
    phototest_page: np.ndarray, phototest_model: PageModel
) -> None:
    m = phototest_model
    renderer = CloseViewRenderer(phototest_page, m.text_height_px, RenderSettings())
    localiser = Localiser(m)
    assert localiser.locate(renderer.render(_on_word(m, "This"), 0, (0, 0))) is not None
    assert localiser.locate(np.full((240, 320, 3), 30, np.uint8)) is None
    assert not localiser.tracking
    far = _on_word(m, "lazy", -10.0)
    found = None
    for _ in range(4):
        found = found or localiser.locate(renderer.render(far, 0, (0, 0)))
    assert found is not None
    x, y = found.to_page(*renderer.reading_point)
    assert math.hypot(x - far.x, y - far.y) < 2.0
