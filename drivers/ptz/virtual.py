"""The virtual PTZ camera: the rendered table scene behind the PtzCamera interface."""

from __future__ import annotations

import numpy as np

from drivers.ptz.base import PtzCamera, PtzPosition
from vision.ptz.scene import Scene


class VirtualPtzCamera(PtzCamera):
    """Moves instantly, within the EVI-D100's range, and renders what it would see."""

    name = "virtual"

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        pan, tilt = scene.home_pose()
        self._pos = PtzPosition(pan, tilt, 1.0)
        self.moves = 0
        self.frames = 0

    def move_to(self, pan_deg: float, tilt_deg: float, zoom: float) -> PtzPosition:
        self.limits.check(pan_deg, tilt_deg, zoom)
        self._pos = PtzPosition(pan_deg, tilt_deg, zoom)
        self.moves += 1
        return self._pos

    def position(self) -> PtzPosition:
        return self._pos

    def capture(self) -> np.ndarray:
        self.frames += 1
        p = self._pos
        return self.scene.render(p.pan_deg, p.tilt_deg, p.zoom)
