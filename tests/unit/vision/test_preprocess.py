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
