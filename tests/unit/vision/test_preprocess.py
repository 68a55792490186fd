from __future__ import annotations

import cv2
import numpy as np

from vision.preprocess import binarize, clean_binary, reading_order, word_boxes


def _page(words: list[tuple[str, int, int]]) -> np.ndarray:
    img = np.full((200, 600), 235, np.uint8)
    for text, x, y in words:
        cv2.putText(img, text, (x, y), cv2.FONT_HERSHEY_SIMPLEX, 1.0, 20, 2, cv2.LINE_AA)
    return img


def test_word_boxes_find_each_word_in_reading_order() -> None:
    img = _page([("alpha", 20, 60), ("beta", 220, 60), ("gamma", 20, 150), ("delta", 260, 150)])
    ink = clean_binary(binarize(img))
    lines = reading_order(word_boxes(ink))
    assert [len(line) for line in lines] == [2, 2]
    first, second = lines
    assert first[0].x < first[1].x and first[0].cy < second[0].cy
    assert 15 <= first[0].x <= 25


def test_uneven_light_still_binarizes_text_only() -> None:
    img = _page([("shadow", 40, 100)]).astype(np.float32)
    ramp = np.linspace(0.35, 1.0, img.shape[1])[None, :]
    dim = (img * ramp).astype(np.uint8)
    ink = clean_binary(binarize(dim))
    boxes = word_boxes(ink)
    assert len(boxes) == 1
    # the dark left side of the page is not mistaken for ink
    assert ink[:, :30].sum() == 0


def test_blank_page_has_no_words() -> None:
    assert word_boxes(clean_binary(binarize(np.full((100, 100), 200, np.uint8)))) == []


def test_binarize_marks_the_same_pixels_as_opencvs_adaptive_threshold() -> None:
    # binarize builds the threshold from 8-bit steps (less memory); the ink must not change
    from tests.conftest import SCANS
    from vision.preprocess import PreprocessSettings, smooth

    gray = cv2.imread(str(SCANS / "8087_054.3B.tif"), cv2.IMREAD_GRAYSCALE)[:1200, :1600]
    for settings in (PreprocessSettings(), PreprocessSettings(block_fraction=0.1, threshold_c=3)):
        block = max(int(min(gray.shape) * settings.block_fraction) | 1, 15)
        expected = cv2.adaptiveThreshold(
            smooth(gray, settings.blur_ksize),
            255,
            cv2.ADAPTIVE_THRESH_GAUSSIAN_C,
            cv2.THRESH_BINARY_INV,
            block,
            settings.threshold_c,
        )
        got = binarize(gray, settings)
        assert got.dtype == np.uint8
        assert np.count_nonzero(expected) > 10_000  # the crop holds print
        assert np.array_equal(got, expected)


def test_clean_binary_keeps_letters_as_one_byte_ink() -> None:
    ink = binarize(_page([("alpha", 20, 60)]))
    ink[150:190, 10:590] = 255  # a wide bar: not a letter
    cleaned = clean_binary(ink)
    assert cleaned.dtype == np.uint8
    assert set(np.unique(cleaned)) == {0, 255}
    assert cleaned[150:190].sum() == 0 and cleaned[:100].sum() > 0
