from __future__ import annotations

import cv2
import numpy as np
import pytest

from drivers.ptz.virtual import VirtualPtzCamera
from tests.conftest import SCANS
from vision.ocr import best_engine
from vision.ptz import geometry as g
from vision.ptz.calibrate import Calibration
from vision.ptz.frames import capture_views
from vision.ptz.pictures import MAP_MARGIN_MM, MAP_PX_PER_MM, mask_pictures, picture_map
from vision.ptz.pipeline import read_ptz
from vision.ptz.scene import Scene

VIEW_PX_PER_MM = 5.0
FRAME_PX_PER_MM = 300 / 25.4


def synthetic_view(shadow: bool) -> np.ndarray:
    """A 640 x 480 view at 5 px/mm: lines of print, a photograph, optionally an arm's shadow."""
    rng = np.random.default_rng(1)
    view = np.full((480, 640), 210.0)
    for y in range(20, 470, 22):  # print: thin strokes in words along lines
        for x in range(20, 620, 60):
            for k in range(0, 40, 6):
                cv2.line(view, (x + k, y), (x + k + 3, y + 9), 40.0, 1)
    # A photograph 30 x 40 mm: dark, blotchy, with a few light patches, sharp edges.
    photo = cv2.GaussianBlur(rng.uniform(20, 140, (200, 150)), (0, 0), 6)
    photo[60:80, 40:70] = 190
    view[150:350, 250:400] = photo
    if shadow:  # soft edges (7 mm), 38 % of the light at its darkest, across the print
        xs = np.arange(640) / VIEW_PX_PER_MM
        inside = 1 / (1 + np.exp(-(xs - 20) / 7)) * 1 / (1 + np.exp(-(60 - xs) / 7))
        view *= 1 - 0.62 * inside[None, :]
    return np.clip(view + rng.normal(0, 2.5, view.shape), 0, 255).astype(np.uint8)


def map_value(pictures: np.ndarray, view_x: float, view_y: float) -> int:
    mm = np.array([view_x, view_y]) / VIEW_PX_PER_MM
    mx, my = np.round((mm + MAP_MARGIN_MM) * MAP_PX_PER_MM).astype(int)
    return int(pictures[my, mx])


@pytest.mark.parametrize("shadow", [False, True])
def test_the_photograph_is_found_whole_and_print_and_shadow_are_not(shadow: bool) -> None:
    h2 = g.scaling(FRAME_PX_PER_MM / VIEW_PX_PER_MM)  # the view lies square on the board
    pictures = picture_map([synthetic_view(shadow)], [h2], (130.0, 100.0), FRAME_PX_PER_MM)
    assert map_value(pictures, 325, 250) == 1  # the photograph's middle
    assert map_value(pictures, 305, 215) == 1  # its light patch is part of it
    assert map_value(pictures, 252, 152) == 1  # and its edge
    assert map_value(pictures, 325, 120) == 0  # print above it
    assert map_value(pictures, 100, 250) == 0  # print under the shadow (x 20-60 mm)
    assert map_value(pictures, 200, 100) == 0  # and in its darkest part
    assert map_value(pictures, 560, 400) == 0


def test_mask_pictures_whites_out_only_the_photograph() -> None:
    pictures = np.zeros((100, 100), np.uint8)
    pictures[50:60, 50:60] = 1  # map px -> frame px: minus the margin, times f / 2
    layout = np.zeros((400, 400), np.uint8)
    out = mask_pictures(layout, pictures, (0, 0), FRAME_PX_PER_MM)
    s = FRAME_PX_PER_MM / MAP_PX_PER_MM
    x = int((55 - MAP_MARGIN_MM * MAP_PX_PER_MM) * s)
    assert out[x, x] == 255
    assert out[10, 10] == 0 and out[390, 390] == 0
    assert (out == 255).sum() < 0.2 * out.size


def test_a_page_with_a_photograph_is_read_in_order_in_dim_light(
    calibration: Calibration,
    wordscore,  # type: ignore[no-untyped-def]
) -> None:
    # 8087_054.3B has a photograph between its columns; its speckle once made Tesseract read
    # a column out of order in dim light (64 % in order at 87 % of the words found).
    engine = best_engine()
    try:
        zoom0, views = capture_views(
            VirtualPtzCamera(Scene.for_page(SCANS / "8087_054.3B.tif", "dim")), calibration
        )
        reading = read_ptz(zoom0, views, calibration, engine)
    finally:
        engine.close()
    truth = (SCANS / "8087_054.3B.txt").read_text()
    assert wordscore.recall(truth, reading.text) >= 0.85
    assert wordscore.accuracy(truth, reading.text) >= 0.8
