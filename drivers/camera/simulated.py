"""The simulated fingertip camera as a camera source: a real page image read at a given speed."""

from __future__ import annotations

import time

import numpy as np

from drivers.camera.base import CameraSource, Frame
from vision.page_model import PageModel
from vision.synth.camera import SimFrame, SimulatedFingertip
from vision.synth.render import RenderSettings
from vision.synth.trajectory import TrajectorySettings


class SimulatedCamera(CameraSource):
    name = "simulated"
    description = "simulated fingertip camera over a page image"

    def __init__(
        self,
        page: np.ndarray,
        model: PageModel,
        trajectory: TrajectorySettings | None = None,
        render: RenderSettings | None = None,
        fps: float = 30.0,
        realtime: bool = False,
    ) -> None:
        self._sim = SimulatedFingertip(page, model, trajectory, render, fps)
        self.fps = fps
        self.realtime = realtime
        self._index = 0
        self._t0: float | None = None
        self.last: SimFrame | None = None  # the ground truth of the frame last read

    @classmethod
    def check(cls) -> bool:
        return True

    @property
    def simulator(self) -> SimulatedFingertip:
        return self._sim

    @property
    def word_sequence(self) -> list[int]:
        """Ground truth: the page model's word ids in the order the simulated reader reads them."""
        return self._sim.word_sequence

    def open(self) -> None:
        if self._t0 is not None:
            return  # already open
        self._index = 0
        self._t0 = time.monotonic()

    def read(self, timeout_s: float = 2.0) -> Frame | None:
        if self._t0 is None:
            self.open()
        assert self._t0 is not None
        if self._index >= self._sim.frame_count:
            return None
        sim = self._sim.frame(self._index)
        if self.realtime:
            wait = self._t0 + sim.t_s - time.monotonic()
            if wait > 0:
                time.sleep(min(wait, timeout_s))
        self._index += 1
        self.last = sim
        return Frame(sim.image, sim.t_s, sim.index)

    def close(self) -> None:
        self._t0 = None
