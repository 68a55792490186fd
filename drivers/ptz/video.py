"""Frames from the PTZ camera's video output through OpenCV (a capture card or USB grabber)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from drivers.errors import DeviceNotFound, HardwareFault

STALE_FRAMES = 4  # frames buffered by the driver while the head was still moving


def opencv_frames(device: str) -> tuple[Callable[[], np.ndarray], Callable[[], None]]:
    """A function giving a fresh frame from ``device`` (an index or a path), and its release."""
    import cv2

    cap = cv2.VideoCapture(int(device) if device.isdigit() else device)
    if not cap.isOpened():
        raise DeviceNotFound(f"cannot open video device {device}")

    def grab() -> np.ndarray:
        for _ in range(STALE_FRAMES):
            cap.grab()
        ok, frame = cap.read()
        if not ok or frame is None:
            raise HardwareFault(f"video device {device} gave no frame")
        return np.asarray(frame)

    return grab, cap.release
