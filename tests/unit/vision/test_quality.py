"""The frame quality gate: what it drops, what it keeps, and that nothing makes it raise."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from vision.page_model import PageModel
from vision.quality import QualityGate, Verdict
from vision.synth.render import CloseViewRenderer, RenderSettings
from vision.synth.trajectory import Pose


@pytest.fixture(scope="module")
def sharp_view(phototest_page: np.ndarray, phototest_model: PageModel) -> np.ndarray:
    w = phototest_model.words[5].box
    renderer = CloseViewRenderer(phototest_page, phototest_model.text_height_px, RenderSettings())
    return renderer.render(Pose(w.cx, w.cy, 8.0, 1.0, "read", 0, 5), 0.0, (0.0, 0.0))


def test_a_readable_close_view_passes(sharp_view: np.ndarray) -> None:
    assert QualityGate().judge(sharp_view).verdict is Verdict.OK


@pytest.mark.parametrize(
    ("make", "verdict"),
    [
        (lambda v: (v * 0.08).astype(np.uint8), Verdict.DARK),  # finger over the lens
        (lambda v: np.clip(v.astype(int) + 200, 0, 255).astype(np.uint8), Verdict.OVEREXPOSED),
        (lambda v: np.full_like(v, 180), Verdict.BLANK),  # margin of the page, no print
        (lambda v: cv2.GaussianBlur(v, (0, 0), 5), Verdict.BLURRED),  # lifted, out of focus
    ],
    ids=["dark", "overexposed", "blank", "blurred"],
)
def test_bad_frames_are_dropped_with_the_reason(sharp_view: np.ndarray, make, verdict) -> None:  # type: ignore[no-untyped-def]
    assert QualityGate().judge(make(sharp_view)).verdict is verdict


@pytest.mark.parametrize(
    "frame",
    [
        None,
        "a string",
        np.zeros(100, np.uint8),  # 1-D
        np.zeros((10, 10), np.uint8),  # too small to hold a word
        np.zeros((240, 320, 7), np.uint8),  # 7 channels
        np.zeros((20000, 8), np.uint8),  # absurd shape
        np.full((240, 320), np.nan, np.float32),
        np.zeros((240, 320), np.complex64),
        np.zeros((240, 320), object),
    ],
    ids=["none", "str", "1d", "tiny", "channels", "shape", "nan", "complex", "object"],
)
def test_unexpected_input_is_judged_not_raised(frame: object) -> None:
    assert QualityGate().judge(frame).verdict is Verdict.UNEXPECTED


def test_other_depths_and_layouts_are_understood(sharp_view: np.ndarray) -> None:
    gate = QualityGate()
    gray = cv2.cvtColor(sharp_view, cv2.COLOR_BGR2GRAY)
    assert gate.judge(gray).ok
    assert gate.judge(gray.astype(np.uint16) * 257).ok  # 16-bit sensor data
    assert gate.judge(gray.astype(np.float32) / 255).ok  # float 0-1
    assert gate.judge(cv2.cvtColor(sharp_view, cv2.COLOR_BGR2BGRA)).ok
    big = cv2.resize(sharp_view, (1920, 1440))
    assert gate.judge(big).ok
