"""The simulated fingertip camera: reading trajectories over a real page and close views rendered
along them, with the ground truth (pose and word sequence) for tests and benchmarks."""

from __future__ import annotations

from vision.synth.camera import SimFrame, SimulatedFingertip
from vision.synth.render import CloseViewRenderer, RenderSettings
from vision.synth.trajectory import ReadingTrajectory, TrajectorySettings, plan_reading

__all__ = [
    "CloseViewRenderer",
    "ReadingTrajectory",
    "RenderSettings",
    "SimFrame",
    "SimulatedFingertip",
    "TrajectorySettings",
    "plan_reading",
]
