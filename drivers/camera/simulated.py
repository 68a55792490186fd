"""A simulated camera as a camera source: frames from any renderer, optionally in real time.

The renderer (for the fingertip camera over a page, ``vision.synth.camera.SimulatedFingertip``)
is passed in, so this driver needs nothing from ``vision/``: anything with ``frame_count``,
``fps`` and ``frame(index)`` returning an object with ``image``, ``t_s`` and ``index`` will do.
"""

from __future__ import annotations

import time
from typing import Protocol

import numpy as np

from drivers.camera.base import CameraSource, Frame


class RenderedFrame(Protocol):
    @property
    def image(self) -> np.ndarray: ...

    @property
    def t_s(self) -> float: ...

    @property
    def index(self) -> int: ...


class FrameRenderer(Protocol):
    """What draws the simulated camera's frames (the simulated fingertip over a page)."""

    @property
    def frame_count(self) -> int: ...

    @property
    def fps(self) -> float: ...

    def frame(self, index: int) -> RenderedFrame: ...


class SimulatedCamera(CameraSource):
    name = "simulated"
    description = "simulated fingertip camera over a page image"

    def __init__(self, renderer: FrameRenderer, realtime: bool = False) -> None:
        self._renderer = renderer
        self.fps = renderer.fps
        self.realtime = realtime
        self._index = 0
        self._t0: float | None = None
        self.last: RenderedFrame | None = None  # the renderer's frame last read (ground truth)

    @classmethod
    def check(cls) -> bool:
        return True

    @property
    def renderer(self) -> FrameRenderer:
        return self._renderer

    def open(self) -> None:
        if self._t0 is not None:
            return  # already open
        self._index = 0
        self._t0 = time.monotonic()

    def read(self, timeout_s: float = 2.0) -> Frame | None:
        if self._t0 is None:
            self.open()
        assert self._t0 is not None
        if self._index >= self._renderer.frame_count:
            return None
        sim = self._renderer.frame(self._index)
        if self.realtime:
            wait = self._t0 + sim.t_s - time.monotonic()
            if wait > 0:
                time.sleep(min(wait, timeout_s))
        self._index += 1
        self.last = sim
        return Frame(sim.image, sim.t_s, sim.index)

    def close(self) -> None:
        self._t0 = None
