"""Rendering the fingertip camera's close view of a real page image at a given pose.

The view is the page seen through a small camera on the fingertip: a similarity (roll, height)
with a slight tilt, then what a cheap camera and a hand do to it: motion blur along the movement,
defocus when the finger lifts, uneven and changing light, the finger's own shadow over the bottom
of the view, and sensor noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from vision.image_io import to_gray
from vision.synth.trajectory import Pose


@dataclass(frozen=True)
class RenderSettings:
    frame_size: tuple[int, int] = (320, 240)  # width, height
    # Print height in the frame at the calibrated reading height (a tenth of the frame's height
    # shows about four lines: the finger's line and its neighbours).
    text_height_frac: float = 0.1
    reading_point_frac: tuple[float, float] = (0.5, 0.45)
    exposure_s: float = 0.012
    noise_sigma: float = 3.0
    lighting: bool = True
    finger_shadow: bool = True
    tilt: float = 0.08  # perspective from the finger's pitch, fraction of the view
    seed: int = 2


class CloseViewRenderer:
    """Renders close views of one page image (the page is the source, not the page model)."""

    def __init__(self, page: np.ndarray, text_height_px: float, settings: RenderSettings) -> None:
        gray = to_gray(page)
        # Pyramid of the page so strong reductions are rendered without aliasing.
        # uint8 (not float) so a 300 dpi page costs ~11 MB, not ~45 MB, in the follower's process
        self._levels: list[np.ndarray] = [gray]
        while min(self._levels[-1].shape) > 64 and len(self._levels) < 5:
            self._levels.append(cv2.pyrDown(self._levels[-1]))
        self.settings = settings
        w, h = settings.frame_size
        self.base_scale = settings.text_height_frac * h / max(text_height_px, 1.0)
        self.reading_point = (
            settings.reading_point_frac[0] * w,
            settings.reading_point_frac[1] * h,
        )
        self._rng = np.random.default_rng(settings.seed)
        self._shadow = _finger_shadow(w, h) if settings.finger_shadow else None
        yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
        self._xx = (xx - w / 2) / w
        self._yy = (yy - h / 2) / h

    def homography(self, pose: Pose) -> np.ndarray:
        """Page pixels -> frame pixels for a pose."""
        s = self.base_scale / pose.height
        a = math.radians(pose.angle_deg)
        c, sn = math.cos(a) * s, math.sin(a) * s
        rx, ry = self.reading_point
        to_origin = np.array([[1, 0, -pose.x], [0, 1, -pose.y], [0, 0, 1]], dtype=np.float64)
        sim = np.array([[c, -sn, rx], [sn, c, ry], [0, 0, 1]], dtype=np.float64)
        h = sim @ to_origin
        if self.settings.tilt:
            h_px = self.settings.frame_size[1]
            # far edge of the view (top) slightly smaller than the near edge: the finger's pitch
            k = self.settings.tilt / h_px
            tilt = np.array([[1, 0, 0], [0, 1, 0], [0, -k, 1 + k * ry]], dtype=np.float64)
            h = tilt @ h
        return h / h[2, 2]

    def render(self, pose: Pose, t_s: float, velocity_px_s: tuple[float, float]) -> np.ndarray:
        """The BGR close view at a pose; velocity (frame px/s) sets the motion blur."""
        st = self.settings
        w, h = st.frame_size
        hom = self.homography(pose)
        s = self.base_scale / pose.height
        level = 0
        while level + 1 < len(self._levels) and s * (2 ** (level + 1)) <= 1.0:
            level += 1
        src = self._levels[level]
        up = np.diag([2.0**level, 2.0**level, 1.0])
        view = cv2.warpPerspective(
            src,
            hom @ up,
            (w, h),
            flags=cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=235,
        )
        view = view.astype(np.float32)
        if st.lighting:
            gain = 0.75 + 0.2 * math.sin(t_s / 3.7) + 0.05 * math.sin(t_s * 1.3)
            gx = 0.25 * math.sin(t_s / 2.9)
            gy = 0.25 * math.cos(t_s / 4.1)
            light = gain * (1 + gx * self._xx + gy * self._yy) - 0.35 * (self._xx**2 + self._yy**2)
            view = view * light + 10 * math.sin(t_s / 5.0)
        if self._shadow is not None:
            view = view * self._shadow
        vx, vy = velocity_px_s
        length = math.hypot(vx, vy) * st.exposure_s
        if length >= 1.5:
            view = cv2.filter2D(view, -1, _motion_kernel(vx, vy, length))
        defocus = max(0.0, (pose.height - 1.35) * 2.5)
        if defocus > 0.3:
            view = cv2.GaussianBlur(view, (0, 0), defocus)
        if st.noise_sigma:
            noise = np.asarray(self._rng.normal(0.0, st.noise_sigma, view.shape), np.float32)
            view = view + noise
        gray = np.clip(view, 0, 255).astype(np.uint8)
        return cv2.cvtColor(gray, cv2.COLOR_GRAY2BGR)


def _finger_shadow(w: int, h: int) -> np.ndarray:
    """The fingertip over the bottom of the view: dark, soft-edged, about a fifth of the frame."""
    mask = np.ones((h, w), np.float32)
    centre = (int(w * 0.55), int(h * 1.08))
    axes = (int(w * 0.28), int(h * 0.33))
    cv2.ellipse(mask, centre, axes, 0, 0, 360, 0.25, -1)
    k = max(3, (w // 16) | 1)
    return cv2.GaussianBlur(mask, (k, k), 0)


def _motion_kernel(vx: float, vy: float, length: float) -> np.ndarray:
    n = int(min(25, math.ceil(length))) | 1
    kernel = np.zeros((n, n), np.float32)
    c = n // 2
    ux, uy = vx / max(math.hypot(vx, vy), 1e-6), vy / max(math.hypot(vx, vy), 1e-6)
    half = min(length, n) / 2
    cv2.line(
        kernel,
        (round(c - ux * half), round(c - uy * half)),
        (round(c + ux * half), round(c + uy * half)),
        1.0,
        1,
    )
    return kernel / max(kernel.sum(), 1e-6)
