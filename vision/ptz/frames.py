"""Taking and storing the frames of a PTZ reading: the zoom-0 frame and the calibrated views."""

from __future__ import annotations

import json
import os
from pathlib import Path

import cv2
import numpy as np

from vision.errors import BadImage
from vision.image_io import load_image
from vision.ptz.calibrate import Calibration, FrameSource

ZOOM0_NAME = "zoom0.png"
POSES_NAME = "poses.json"


def view_name(index: int) -> str:
    return f"view_{index:02d}.png"


def capture_views(source: FrameSource, calib: Calibration) -> tuple[np.ndarray, list[np.ndarray]]:
    """The zoom-0 frame at the home pose, then one frame at each calibrated pose."""
    zoom0 = source.capture_at(calib.home[0], calib.home[1], 1.0)
    views = [source.capture_at(v.pan_deg, v.tilt_deg, v.zoom) for v in calib.views]
    return zoom0, views


def save_frames(
    folder: str | os.PathLike[str],
    zoom0: np.ndarray,
    views: list[np.ndarray],
    home: tuple[float, float],
    poses: list[tuple[float, float, float]],
) -> None:
    """Write the frames as PNG with their poses, in the layout ``load_frames`` reads."""
    d = Path(folder)
    d.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(d / ZOOM0_NAME), zoom0)
    for i, v in enumerate(views):
        cv2.imwrite(str(d / view_name(i)), v)
    doc = {"home": list(home), "views": [list(p) for p in poses]}
    (d / POSES_NAME).write_text(json.dumps(doc, indent=1))


def load_frames(
    folder: str | os.PathLike[str],
) -> tuple[np.ndarray, list[np.ndarray], tuple[float, float], list[tuple[float, float, float]]]:
    """The zoom-0 frame, the views (view_00.png, ...), the home pose and each view's pose."""
    d = Path(folder)
    if not d.is_dir():
        raise BadImage(f"{d} is not a folder of frames")
    zoom0 = load_image(d / ZOOM0_NAME)
    views = []
    i = 0
    while (d / view_name(i)).exists():
        views.append(load_image(d / view_name(i)))
        i += 1
    if not views:
        raise BadImage(f"{d} holds no zoomed views ({view_name(0)}, ...)")
    home: tuple[float, float] = (0.0, 0.0)
    poses: list[tuple[float, float, float]] = []
    if (d / POSES_NAME).exists():
        try:
            doc = json.loads((d / POSES_NAME).read_text())
            home = (float(doc["home"][0]), float(doc["home"][1]))
            poses = [(float(p[0]), float(p[1]), float(p[2])) for p in doc["views"]]
        except (OSError, ValueError, KeyError, TypeError, IndexError) as exc:
            raise BadImage(f"{d / POSES_NAME} is not a poses file: {exc}") from exc
        if len(poses) != len(views):
            raise BadImage(f"{d / POSES_NAME} lists {len(poses)} poses for {len(views)} views")
    return zoom0, views, home, poses
