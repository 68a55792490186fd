"""The simulated fingertip camera: frames along a reading trajectory, each with its ground truth."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from vision.page_model import PageModel
from vision.synth.render import CloseViewRenderer, RenderSettings
from vision.synth.trajectory import Pose, ReadingTrajectory, TrajectorySettings


@dataclass
class SimFrame:
    """One close view and what was really under the finger."""

    index: int
    t_s: float
    image: np.ndarray  # BGR, frame_size
    pose: Pose
    page_to_frame: np.ndarray  # 3x3 true homography, page px -> frame px


class SimulatedFingertip:
    """A fingertip camera reading a real page image at a given speed, frame by frame.

    The trajectory is planned from the page model's lines and words (the only ground truth a
    photo has); the frames are rendered from the page image itself.
    """

    def __init__(
        self,
        page: np.ndarray,
        model: PageModel,
        trajectory: TrajectorySettings | None = None,
        render: RenderSettings | None = None,
        fps: float = 30.0,
    ) -> None:
        self.trajectory = ReadingTrajectory(model, trajectory or TrajectorySettings())
        self.renderer = CloseViewRenderer(page, model.text_height_px, render or RenderSettings())
        self.fps = fps
        self.frame_count = int(self.trajectory.duration_s * fps) + 1

    @property
    def word_sequence(self) -> list[int]:
        """Ground truth: the page model's word ids in the order the reader passes them."""
        return self.trajectory.word_sequence

    @property
    def reading_point_px(self) -> tuple[float, float]:
        return self.renderer.reading_point

    def frame(self, index: int) -> SimFrame:
        t = index / self.fps
        pose = self.trajectory.pose_at(t)
        hom = self.renderer.homography(pose)
        # velocity in the frame: where this page point goes between two instants of the exposure
        dt = 1.0 / (4 * self.fps)
        ahead = self.trajectory.pose_at(t + dt)
        hom_ahead = self.renderer.homography(ahead)
        p = np.linalg.solve(hom, [*self.renderer.reading_point, 1.0])
        q = hom_ahead @ p
        q = q[:2] / q[2]
        vx = (self.renderer.reading_point[0] - q[0]) / dt
        vy = (self.renderer.reading_point[1] - q[1]) / dt
        image = self.renderer.render(pose, t, (vx, vy))
        return SimFrame(index, t, image, pose, hom)

    def __iter__(self) -> Iterator[SimFrame]:
        for i in range(self.frame_count):
            yield self.frame(i)
