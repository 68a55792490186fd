from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vision.errors import BadImage
from vision.image_io import load_image, to_gray


def test_missing_empty_corrupt_and_folder_are_bad_images(tmp_path: Path) -> None:
    with pytest.raises(BadImage, match="no such image"):
        load_image(tmp_path / "nope.png")
    (tmp_path / "empty.png").write_bytes(b"")
    with pytest.raises(BadImage, match="empty"):
        load_image(tmp_path / "empty.png")
    (tmp_path / "junk.png").write_bytes(b"not an image at all")
    with pytest.raises(BadImage, match="cannot be decoded"):
        load_image(tmp_path / "junk.png")
    with pytest.raises(BadImage, match="folder"):
        load_image(tmp_path)


def test_to_gray_keeps_grey_and_converts_colour() -> None:
    grey = np.full((4, 5), 7, np.uint8)
    assert to_gray(grey) is grey
    colour = np.zeros((4, 5, 3), np.uint8)
    assert to_gray(colour).shape == (4, 5)
