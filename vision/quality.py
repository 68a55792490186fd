"""The frame quality gate: frames not worth locating or reading are dropped in well under 1 ms.

Anything a camera can hand over is judged without raising: None, empty or odd-shaped arrays,
other dtypes, NaNs, frames that are dark (covered lens, finger over the camera), overexposed
(lamp glare), blank (nothing printed in view, or the camera lifted off the page) or blurred.
Statistics come from a strided sample of the frame, so a big frame costs no more than a small one.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import cv2
import numpy as np

SAMPLE_WIDTH_PX = 160  # the gate looks at about 160x120 pixels whatever the frame size
MIN_SIDE_PX = 32
MAX_SIDE_PX = 8192


class Verdict(enum.Enum):
    OK = "ok"
    UNEXPECTED = "unexpected"  # not an image: None, wrong type, shape, dtype, NaN, tiny
    DARK = "dark"
    OVEREXPOSED = "overexposed"
    BLANK = "blank"
    BLURRED = "blurred"


@dataclass(frozen=True)
class GateSettings:
    dark_mean: float = 35.0
    overexposed_mean: float = 235.0
    saturated_fraction: float = 0.6
    blank_std: float = 7.0
    # Print in focus has strong second derivatives relative to its contrast; a defocused or
    # smeared view keeps contrast but loses them.
    min_sharpness: float = 0.3


@dataclass(frozen=True)
class Judgement:
    verdict: Verdict
    mean: float = 0.0
    std: float = 0.0
    sharpness: float = 0.0

    @property
    def ok(self) -> bool:
        return self.verdict is Verdict.OK


class QualityGate:
    """Judges frames before anything else looks at them. Never raises, never blocks."""

    def __init__(self, settings: GateSettings | None = None) -> None:
        self.settings = settings or GateSettings()

    def judge(self, frame: object) -> Judgement:
        sample = _sample(frame)
        if sample is None:
            return Judgement(Verdict.UNEXPECTED)
        s = self.settings
        mean_a, std_a = cv2.meanStdDev(sample)
        mean, std = float(mean_a[0, 0]), float(std_a[0, 0])
        if mean < s.dark_mean:
            return Judgement(Verdict.DARK, mean, std)
        saturated = np.count_nonzero(sample >= 250) / sample.size
        if mean > s.overexposed_mean or saturated > s.saturated_fraction:
            return Judgement(Verdict.OVEREXPOSED, mean, std)
        if std < s.blank_std:
            return Judgement(Verdict.BLANK, mean, std)
        lap = cv2.Laplacian(sample, cv2.CV_16S, ksize=1)
        _m, lap_std = cv2.meanStdDev(lap)
        sharpness = float(lap_std[0, 0]) / (std + 1e-6)
        if sharpness < s.min_sharpness:
            return Judgement(Verdict.BLURRED, mean, std, sharpness)
        return Judgement(Verdict.OK, mean, std, sharpness)


def _sample(frame: object) -> np.ndarray | None:
    """A small 8-bit grey view of the frame, or None when it is not a usable image."""
    if not isinstance(frame, np.ndarray) or frame.ndim not in (2, 3):
        return None
    h, w = frame.shape[:2]
    if min(h, w) < MIN_SIDE_PX or max(h, w) > MAX_SIDE_PX:
        return None
    if frame.ndim == 3 and frame.shape[2] not in (1, 3, 4):
        return None
    step = max(1, w // SAMPLE_WIDTH_PX)
    sample = frame[::step, ::step]
    if sample.ndim == 3:
        sample = sample[:, :, 1] if sample.shape[2] >= 3 else sample[:, :, 0]  # green: luma-like
    if sample.dtype == np.uint8:
        return np.ascontiguousarray(sample)
    if sample.dtype == np.uint16:
        return (sample >> 8).astype(np.uint8)
    if sample.dtype.kind == "f":
        if not np.isfinite(sample).all():
            return None
        top = 1.0 if float(sample.max()) <= 1.0 else 255.0
        return np.clip(sample * (255.0 / top), 0, 255).astype(np.uint8)
    return None
