from __future__ import annotations

import numpy as np
import pytest

from drivers.ptz.virtual import VirtualPtzCamera
from tests.conftest import SCANS
from vision.boxes import Box
from vision.errors import BadImage
from vision.ocr import best_engine
from vision.ptz.calibrate import Calibration
from vision.ptz.frames import capture_views
from vision.ptz.pipeline import binarize_cut, layout_words, read_ptz, split_box
from vision.ptz.scene import Scene


@pytest.fixture(scope="module")
def engine():  # type: ignore[no-untyped-def]
    e = best_engine()
    yield e
    e.close()


@pytest.mark.parametrize("lighting", ["even", "shadow"])
def test_phototest_is_read_through_the_zoomed_views(
    calibration: Calibration,
    engine,
    wordscore,
    lighting: str,  # type: ignore[no-untyped-def]
) -> None:
    zoom0, views = capture_views(
        VirtualPtzCamera(Scene.for_page(SCANS / "phototest.tif", lighting)), calibration
    )
    reading = read_ptz(zoom0, views, calibration, engine)
    truth = (SCANS / "phototest.txt").read_text()
    assert wordscore.accuracy(truth, reading.text) >= 0.95
    # Plain Tesseract on the same zoom-0 frame reads next to nothing: the views did the work.
    assert wordscore.accuracy(truth, engine.recognize(zoom0).text) < 0.3
    assert reading.mean_enlargement > 4
    assert set(reading.timings_ms) == {
        "segment",
        "assign",
        "cut",
        "pictures",
        "layout",
        "ocr",
        "order",
    }
    # Words come back in zoom-0 coordinates, on the page.
    xs = [w.box.cx for w in reading.words]
    assert min(xs) > 200 and max(xs) < 440


def test_wrong_number_of_views_is_bad_input(calibration: Calibration, engine) -> None:  # type: ignore[no-untyped-def]
    frame = np.zeros((480, 640, 3), np.uint8)
    with pytest.raises(BadImage, match="views"):
        read_ptz(frame, [frame] * 3, calibration, engine)


def test_split_box_cuts_at_the_gap_between_words() -> None:
    ink = np.zeros((20, 100), np.uint8)
    ink[5:15, 5:45] = 255
    ink[5:15, 52:95] = 255
    left, right = split_box(Box(0, 0, 100, 20), ink)
    assert 45 <= left.x2 <= 52 and right.x == left.x2 and right.x2 == 100


def test_binarize_cut_keeps_ink_under_uneven_light() -> None:
    img = np.full((60, 300), 230, np.float32)
    for x in range(30, 270, 20):
        img[20:40, x : x + 3] = 40  # strokes 3 px wide
    ramp = np.linspace(0.3, 1.0, 300)[None, :]
    binary = binarize_cut((img * ramp).astype(np.uint8), 10.0)
    assert (binary[22:38, 31:270:20] == 0).mean() > 0.95
    assert (binary[:15] == 255).mean() > 0.98


def test_layout_places_each_cut_at_its_frame_position() -> None:
    from vision.ptz.pipeline import WordCut

    a = np.full((10, 20), 255, np.uint8)
    a[2:8, 2:18] = 0
    cuts = [
        WordCut(Box(0, 0, 1, 1), 0, Box(100, 50, 20, 10), 9.0, a),
        WordCut(Box(0, 0, 1, 1), 1, Box(300, 90, 20, 10), 9.0, a),
    ]
    canvas, (ox, oy) = layout_words(cuts)
    for c in cuts:
        y, x = c.frame_box.y - oy, c.frame_box.x - ox
        assert (canvas[y + 2 : y + 8, x + 2 : x + 18] == 0).all()
    assert canvas.mean() > 240


def test_a_box_reaching_past_the_board_keeps_its_part_on_it(calibration: Calibration) -> None:
    from vision.ptz import geometry as g
    from vision.ptz.pipeline import BOARD_MARGIN_MM, clip_to_board

    b = calibration.board
    # A box over the board's whole far edge and 25 mm beyond it (a page's edge, say).
    corners_mm = np.array([[20.0, -25.0], [b.width_mm - 20, -25.0], [b.width_mm - 20, 30.0]])
    px = g.apply_h(calibration.h0, corners_mm)
    x0, y0 = int(px[:, 0].min()), int(px[:, 1].min())
    box = Box(x0, y0, int(px[:, 0].max()) - x0, int(px[:, 1].max()) - y0)
    clipped = clip_to_board(box, calibration)
    assert clipped is not None and clipped.y > box.y and clipped.y2 == box.y2
    top_mm = g.apply_h(np.linalg.inv(calibration.h0), np.array([[clipped.cx, clipped.y]]))[0]
    assert -BOARD_MARGIN_MM - 1.5 < top_mm[1] < 0.5
    # A box wholly on the board is left as it is; one wholly off it is gone.
    inner = Box(300, 250, 20, 10)
    assert clip_to_board(inner, calibration) == inner
    assert clip_to_board(Box(0, 0, 30, 20), calibration) is None


def test_the_text_area_is_covered_even_where_no_word_box_was_found() -> None:
    from vision.ptz.pipeline import with_text_area

    boxes = [Box(200, 150, 30, 6), Box(400, 380, 25, 6)]
    out = with_text_area(boxes)
    assert out[:2] == boxes and out[2] == Box(200, 150, 225, 236)
    assert with_text_area([]) == []


def test_what_is_no_letter_is_whited_out_and_a_headline_stays() -> None:
    from vision.ptz.pipeline import drop_non_text

    s = 10.0  # px per mm
    canvas = np.full((600, 900), 255, np.uint8)
    canvas[50:150, 50:250] = 0  # two bold 10 mm letters run together: 20 x 10 mm, solid
    canvas[200:205, 50:450] = 0  # a rule, 40 x 0.5 mm
    canvas[300:560, 500:820] = 0  # a photograph's frame, 32 x 26 mm, hollow
    canvas[310:550, 510:810] = 255
    canvas[400:403, 100:103] = 0  # a speck of 0.3 x 0.3 mm... is a dot, kept
    canvas[450, 100] = 0  # a speck of one pixel is not
    out = drop_non_text(canvas, s)
    assert (out[50:150, 50:250] == 0).all()
    assert (out[200:205, 50:450] == 255).all()
    assert (out[300:560, 500:820] == 255).all()
    assert (out[400:403, 100:103] == 0).all() and out[450, 100] == 255
