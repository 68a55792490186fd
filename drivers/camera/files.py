"""Recorded sources: a video file, or a folder of images (read in name order)."""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path
from typing import Any

import numpy as np

from drivers.camera.base import CameraError, CameraSource, Frame

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".pgm", ".ppm")


class VideoFileSource(CameraSource):
    name = "video"
    description = "a recorded video file"

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self._cap: Any = None
        self._index = 0
        self.fps = 30.0

    @classmethod
    def check(cls) -> bool:
        return importlib.util.find_spec("cv2") is not None

    def open(self) -> None:
        import cv2

        if self._cap is not None:
            return  # already open
        if not self.path.is_file():
            raise CameraError(f"no such video file: {self.path}")
        cap = cv2.VideoCapture(str(self.path))
        if not cap.isOpened():
            cap.release()
            raise CameraError(f"{self.path} is not a video OpenCV can read")
        fps = cap.get(cv2.CAP_PROP_FPS)
        self.fps = float(fps) if fps and 1 <= fps <= 1000 else 30.0
        self._cap = cap
        self._index = 0

    def read(self, timeout_s: float = 2.0) -> Frame | None:
        if self._cap is None:
            self.open()
        ok, image = self._cap.read()
        if not ok or image is None:
            return None
        frame = Frame(image, self._index / self.fps, self._index)
        self._index += 1
        return frame

    def close(self) -> None:
        if self._cap is not None:
            self._cap.release()
            self._cap = None


class ImageFolderSource(CameraSource):
    name = "folder"
    description = "a folder of images, one frame each, in name order"

    def __init__(self, path: str | os.PathLike[str], fps: float = 30.0) -> None:
        self.path = Path(path)
        self.fps = fps
        self._files: list[Path] = []
        self._index = 0
        self.unreadable: list[Path] = []

    @classmethod
    def check(cls) -> bool:
        return importlib.util.find_spec("cv2") is not None

    def open(self) -> None:
        if self._files:
            return  # already open
        if not self.path.is_dir():
            raise CameraError(f"no such folder: {self.path}")
        self._files = sorted(
            p for p in self.path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES and p.is_file()
        )
        if not self._files:
            raise CameraError(f"{self.path} holds no images")
        self._index = 0

    def read(self, timeout_s: float = 2.0) -> Frame | None:
        import cv2

        if not self._files:
            self.open()
        while self._index < len(self._files):
            path = self._files[self._index]
            i = self._index
            self._index += 1
            image = cv2.imdecode(np.fromfile(str(path), dtype=np.uint8), cv2.IMREAD_COLOR)
            if image is None:
                self.unreadable.append(path)  # a broken file is a dropped frame, not the end
                continue
            return Frame(image, i / self.fps, i)
        return None
