"""The page model of a real page: words in reading order, lines, look-ups, features."""

from __future__ import annotations

import time

import numpy as np
import pytest

from tests.conftest import SCANS
from vision.boxes import Box, Word
from vision.page_model import PageModel, PageModelError, model_from_reading
from vision.read_page import PageReading

FIRST_LINES = [
    "This is a lot of 12 point text to test the",
    "ocr code and see if it works on all types",
]


def test_words_come_in_reading_order_line_by_line(phototest_model: PageModel) -> None:
    m = phototest_model
    assert len(m.lines) == 8
    texts = [" ".join(m.words[w].text for w in line.word_ids) for line in m.lines[:2]]
    assert texts == FIRST_LINES
    assert m.reading_order == list(range(len(m.words)))
    for line in m.lines:
        xs = [m.words[w].box.x for w in line.word_ids]
        assert xs == sorted(xs)
        assert all(m.line_of_word[w] == line.index for w in line.word_ids)
    tops = [line.box.cy for line in m.lines]
    assert tops == sorted(tops)


def test_text_height_and_line_pitch_match_the_print(phototest_model: PageModel) -> None:
    # 12 pt print scanned into 640x480: words are ~20-30 px tall, lines ~40 px apart
    assert 15 < phototest_model.text_height_px < 35
    assert 30 < phototest_model.line_pitch_px < 55


def test_point_look_ups_find_the_word_and_line(phototest_model: PageModel) -> None:
    m = phototest_model
    target = next(w for w in m.words if w.text == "point")
    lines = m.lines_near(target.box.cx, target.box.cy, reach_px=m.line_pitch_px)
    assert lines[0].index == target.line
    wid = m.word_in_line_at(lines[0], target.box.cx)
    assert wid is not None and m.words[wid].text == "point"
    # between two words nothing is under the point; far right of the line nothing either
    gap_x = target.box.x - 3
    assert m.word_in_line_at(lines[0], gap_x) is None
    assert m.word_in_line_at(lines[0], 5000) is None


def test_features_cover_the_page(phototest_model: PageModel) -> None:
    f = phototest_model.features
    assert len(f.keypoints_xy) == len(f.descriptors) >= 500
    assert f.descriptors.dtype == np.uint8 and f.descriptors.shape[1] == 32
    h, w = f.flat.shape
    assert f.keypoints_xy[:, 0].max() > 0.7 * w and f.keypoints_xy[:, 1].max() > 0.6 * h
    some = f.corners_in(0, 0, w, h)
    assert len(some) == len(f.corners_xy) > 200
    none = f.corners_in(w + 10, h + 10, w + 100, h + 100)
    assert len(none) == 0


def test_a_page_without_words_is_refused(phototest_page: np.ndarray) -> None:
    with pytest.raises(PageModelError, match="no words"):
        model_from_reading(phototest_page, PageReading([], [], 10.0))


def test_junk_words_are_left_out(phototest_page: np.ndarray) -> None:
    words = [
        Word("real", Box(10, 10, 40, 20), 95.0, 0),
        Word("~~", Box(60, 10, 20, 20), 90.0, 0),  # no letters
        Word("zq", Box(90, 10, 20, 20), 12.0, 0),  # Tesseract's guess at a smudge
        Word("words", Box(120, 12, 50, 20), 91.0, 0),
    ]
    m = model_from_reading(phototest_page, PageReading(words, [], 20.0))
    assert [w.text for w in m.words] == ["real", "words"]


def test_isolated_build_matches_and_reports_bad_images(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from vision.errors import BadImage
    from vision.page_model import build_page_model_isolated

    m = build_page_model_isolated(SCANS / "phototest.tif")
    assert [m.words[w].text for w in m.lines[0].word_ids][:3] == ["This", "is", "a"]
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not an image")
    with pytest.raises(BadImage):
        build_page_model_isolated(bad)


def test_the_word_ocr_worker_reads_a_crop_in_its_own_process(phototest_page: np.ndarray) -> None:
    from vision.page_model import WordOcrWorker

    worker = WordOcrWorker()
    try:
        crop = phototest_page[85:125, 290:375]  # "point" on the first line
        started = time.monotonic()
        early = worker(crop)  # the child is still starting: the page's reading stands, no wait
        assert time.monotonic() - started < 2.0
        assert early == ("", 0.0)
        assert worker.ready(120.0), "the word OCR child never loaded its engine"
        text, conf = worker(crop)
        blank_text, blank_conf = worker(np.full((40, 90, 3), 255, np.uint8))
    finally:
        worker.close()
    assert text == "point" and conf > 60
    # nothing there: Tesseract may guess, but without confidence, so the page's reading stays
    assert blank_text == "" or blank_conf < 50
