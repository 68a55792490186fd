from __future__ import annotations

import numpy as np
import pytest

from drivers.ptz.base import PtzError
from drivers.ptz.virtual import VirtualPtzCamera
from vision.ptz.scene import Scene


def test_the_virtual_camera_renders_what_it_is_aimed_at() -> None:
    cam = VirtualPtzCamera(Scene())
    pan, tilt = cam.scene.home_pose()
    wide = cam.capture_at(pan, tilt, 1.0)
    close = cam.capture_at(pan, tilt, 6.0)
    assert wide.shape == close.shape == (480, 640, 3)
    assert cam.position().zoom == 6.0 and cam.moves == 2 and cam.frames == 2
    assert not np.array_equal(wide, close)


def test_the_virtual_camera_keeps_the_real_ones_limits() -> None:
    cam = VirtualPtzCamera(Scene())
    with pytest.raises(PtzError, match="zoom"):
        cam.move_to(0.0, 0.0, 12.0)
    with pytest.raises(PtzError, match="tilt"):
        cam.move_to(0.0, -30.0, 2.0)
