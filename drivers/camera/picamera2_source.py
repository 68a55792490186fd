"""The Raspberry Pi camera through picamera2 (libcamera), when it is installed."""

from __future__ import annotations

import importlib.util
from collections.abc import Callable
from typing import Any

import numpy as np

from drivers.camera.base import CameraError, LiveCamera
from drivers.errors import DeviceNotFound, MissingDriverDependency


class Picamera2Camera(LiveCamera):
    name = "picamera2"
    description = "Raspberry Pi camera through picamera2"

    def __init__(self, camera_num: int = 0, width: int = 320, height: int = 240) -> None:
        super().__init__()
        self.camera_num = camera_num
        self.width, self.height = width, height
        self._cam: Any = None

    @classmethod
    def check(cls) -> bool:
        return importlib.util.find_spec("picamera2") is not None

    def _start(self) -> tuple[Callable[[], np.ndarray | None], str]:
        if not self.check():
            raise MissingDriverDependency(
                "picamera2 is not installed (Raspberry Pi OS: python3-picamera2)"
            )
        from picamera2 import Picamera2  # type: ignore[import-not-found]

        try:
            cameras = Picamera2.global_camera_info()
        except Exception as exc:  # libcamera's own errors vary by version
            raise CameraError(f"libcamera failed: {exc}") from exc
        if self.camera_num >= len(cameras):
            raise DeviceNotFound(f"no Pi camera {self.camera_num} ({len(cameras)} found)")
        cam = Picamera2(self.camera_num)
        config = cam.create_video_configuration(
            main={"size": (self.width, self.height), "format": "BGR888"}, buffer_count=2
        )
        cam.configure(config)
        cam.start()
        self._cam = cam
        return (lambda: cam.capture_array("main")), f"picamera{self.camera_num}"

    def _release(self) -> None:
        if self._cam is not None:
            try:
                self._cam.stop()
            finally:
                self._cam.close()
                self._cam = None
