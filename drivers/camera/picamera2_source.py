"""The Raspberry Pi camera through picamera2 (libcamera), when it is installed."""

from __future__ import annotations

import importlib.util
from typing import Any

from drivers.camera.base import CameraError, CameraSource, CaptureThread, Frame
from drivers.errors import DeviceNotFound, MissingDriverDependency


class Picamera2Camera(CameraSource):
    name = "picamera2"
    description = "Raspberry Pi camera through picamera2"

    def __init__(self, camera_num: int = 0, width: int = 320, height: int = 240) -> None:
        self.camera_num = camera_num
        self.width, self.height = width, height
        self._cam: Any = None
        self._thread: CaptureThread | None = None

    @classmethod
    def check(cls) -> bool:
        return importlib.util.find_spec("picamera2") is not None

    def open(self) -> None:
        if self._thread is not None:
            return  # already open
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
        self._thread = CaptureThread(
            lambda: cam.capture_array("main"), f"picamera{self.camera_num}"
        )
        self._thread.start()

    def read(self, timeout_s: float = 2.0) -> Frame | None:
        if self._thread is None:
            self.open()
        assert self._thread is not None
        return self._thread.read(timeout_s)

    def close(self) -> None:
        if self._thread is not None:
            self._thread.stop()
            self._thread = None
        if self._cam is not None:
            try:
                self._cam.stop()
            finally:
                self._cam.close()
                self._cam = None
