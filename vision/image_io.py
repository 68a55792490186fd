"""Loading page images with clear errors for missing, unreadable, corrupt or empty files."""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from vision.errors import BadImage


def load_image(path: str | os.PathLike[str]) -> np.ndarray:
    """Read an image file as 8-bit BGR (or grey), or raise :class:`BadImage` saying why."""
    p = Path(path)
    if not p.exists():
        raise BadImage(f"no such image: {p}")
    if p.is_dir():
        raise BadImage(f"{p} is a folder, not an image")
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise BadImage(f"cannot read {p}: {exc.strerror or exc}") from exc
    if not data:
        raise BadImage(f"{p} is empty")
    image = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_COLOR)
    if image is None or image.size == 0:
        raise BadImage(
            f"{p} is cannot decode: not an image OpenCV reads (corrupt or unsupported format)"
        )
    return image


def to_gray(image: np.ndarray) -> np.ndarray:
    """8-bit single-channel view of an image."""
    if image.ndim == 2:
        gray = image
    elif image.shape[2] == 4:
        gray = cv2.cvtColor(image, cv2.COLOR_BGRA2GRAY)
    else:
        gray = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    if gray.dtype != np.uint8:
        gray = cv2.normalize(gray, None, 0, 255, cv2.NORM_MINMAX).astype(np.uint8)
    return gray
