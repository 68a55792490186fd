"""One calibration of the virtual scene shared by the PTZ tests (it takes a few seconds)."""

from __future__ import annotations

import pytest

from drivers.ptz.virtual import VirtualPtzCamera
from vision.ptz.calibrate import Calibration, calibrate
from vision.ptz.scene import Scene


@pytest.fixture(scope="session")
def board_scene() -> Scene:
    return Scene()


@pytest.fixture(scope="session")
def calibration(board_scene: Scene) -> Calibration:
    calib, _frames = calibrate(VirtualPtzCamera(board_scene), board_scene.home_pose())
    return calib


@pytest.fixture(scope="session")
def wordscore():  # type: ignore[no-untyped-def]
    """The team's word scorer, found beside the checkout or beside its worktree."""
    from benchmarks.ptz import load_wordscore

    return load_wordscore()
