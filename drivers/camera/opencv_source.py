"""USB and V4L2 cameras through OpenCV's VideoCapture; the Raspberry Pi camera shows up here too
through libcamera's V4L2 compatibility layer."""

from __future__ import annotations

import importlib.util
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

from drivers.camera.base import LiveCamera
from drivers.errors import DeviceNotFound, MissingDriverDependency


class OpenCVCamera(LiveCamera):
    name = "opencv"
    description = "USB / V4L2 camera through OpenCV"

    def __init__(
        self, index: int = 0, width: int = 320, height: int = 240, fps: float = 30
    ) -> None:
        super().__init__()
        self.index = index
        self.width, self.height, self.fps = width, height, fps
        self._cap: object | None = None

    @classmethod
    def check(cls) -> bool:
        return importlib.util.find_spec("cv2") is not None

    @staticmethod
    def device_exists(index: int) -> bool:
        """Whether /dev/videoN is there (Linux); elsewhere we cannot tell without opening it."""
        if sys.platform.startswith("linux"):
            return Path(f"/dev/video{index}").exists()
        return True

    def _start(self) -> tuple[Callable[[], np.ndarray | None], str]:
        if not self.check():
            raise MissingDriverDependency("OpenCV (cv2) is not installed")
        import cv2

        if not self.device_exists(self.index):
            raise DeviceNotFound(f"no camera {self.index} (/dev/video{self.index} is missing)")
        cap = cv2.VideoCapture(self.index, cv2.CAP_V4L2 if sys.platform.startswith("linux") else 0)
        if not cap.isOpened():
            cap.release()
            raise DeviceNotFound(f"camera {self.index} could not be opened")
        cap.set(cv2.CAP_PROP_FRAME_WIDTH, self.width)
        cap.set(cv2.CAP_PROP_FRAME_HEIGHT, self.height)
        cap.set(cv2.CAP_PROP_FPS, self.fps)
        cap.set(cv2.CAP_PROP_BUFFERSIZE, 1)  # the newest frame, not a queue of old ones
        self._cap = cap

        def grab() -> np.ndarray | None:
            ok, image = cap.read()
            return image if ok else None

        return grab, f"video{self.index}"

    def _release(self) -> None:
        if self._cap is not None:
            self._cap.release()  # type: ignore[attr-defined]
            self._cap = None
