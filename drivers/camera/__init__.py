"""Camera sources behind one interface: USB/V4L2 (OpenCV), picamera2, video file, image folder,
and the simulated fingertip camera."""

from __future__ import annotations

from drivers.camera.base import CameraError, CameraSource, CameraTimeout, Frame
from drivers.camera.files import ImageFolderSource, VideoFileSource
from drivers.camera.opencv_source import OpenCVCamera
from drivers.camera.picamera2_source import Picamera2Camera
from drivers.errors import DeviceNotFound

# Live cameras in the order they are tried; the Pi camera's own stack first where it exists.
LIVE_PRIORITY: tuple[type[CameraSource], ...] = (Picamera2Camera, OpenCVCamera)


def open_live_camera(index: int = 0, width: int = 320, height: int = 240) -> CameraSource:
    """The first live camera that opens: picamera2 (if installed) then OpenCV's V4L2."""
    errors = []
    for cls in LIVE_PRIORITY:
        if not cls.check():
            continue
        source: CameraSource = (
            Picamera2Camera(index, width, height)
            if cls is Picamera2Camera
            else OpenCVCamera(index, width, height)
        )
        try:
            source.open()
        except (CameraError, DeviceNotFound) as exc:
            errors.append(f"{cls.name}: {exc}")
            continue
        return source
    raise DeviceNotFound(
        "no camera could be opened (" + "; ".join(errors or ["no camera library"]) + ")"
    )


__all__ = [
    "LIVE_PRIORITY",
    "CameraError",
    "CameraSource",
    "CameraTimeout",
    "Frame",
    "ImageFolderSource",
    "OpenCVCamera",
    "Picamera2Camera",
    "VideoFileSource",
    "open_live_camera",
]
