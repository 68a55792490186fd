"""The simulated fingertip camera: trajectories at the reading speed, views, ground truth."""

from __future__ import annotations

import math

import numpy as np

from vision.page_model import PageModel
from vision.synth import RenderSettings, SimulatedFingertip, TrajectorySettings, plan_reading


def test_the_reader_meets_each_word_at_the_reading_speed(phototest_model: PageModel) -> None:
    m = phototest_model
    plan = plan_reading(m, TrajectorySettings(reading_speed_wpm=120, jitter_frac=0, drift_frac=0))
    assert plan.word_sequence == m.reading_order
    line0 = m.lines[0].word_ids
    gaps = np.diff([plan.word_entry_s[w] for w in line0])
    assert np.allclose(gaps, 0.5)  # 120 words a minute
    for wid in m.reading_order:
        t = plan.word_entry_s[wid] + 0.2
        pose = plan.pose_at(t)
        box = m.words[wid].box
        assert pose.word_id == wid
        assert box.x <= pose.x <= box.x2 + 0.5 * m.text_height_px
        assert abs(pose.y - box.cy) < box.h


def test_hand_effects_stay_within_their_ranges(phototest_model: PageModel) -> None:
    plan = plan_reading(phototest_model, TrajectorySettings(lift_every_lines=0))
    poses = [plan.pose_at(t) for t in np.arange(0, plan.duration_s, 0.05)]
    angles = [p.angle_deg for p in poses]
    heights = [p.height for p in poses if p.phase == "read"]
    assert max(map(abs, angles)) <= 22.0 and max(angles) - min(angles) > 15
    assert min(heights) >= 0.69 and max(heights) <= 1.31
    assert {"read", "line_end", "sweep"} <= {p.phase for p in poses}
    pitch = phototest_model.line_pitch_px
    on_line = [p for p in poses if p.phase == "read" and p.word_id is not None]
    offsets = [abs(p.y - phototest_model.words[p.word_id].box.cy) for p in on_line]  # type: ignore[index]
    assert 0.15 * pitch < max(offsets) < 0.6 * pitch  # it drifts, but stays nearer its line


def test_views_show_the_page_where_the_truth_says(
    phototest_page: np.ndarray, phototest_model: PageModel
) -> None:
    for size in ((320, 240), (640, 480)):
        sim = SimulatedFingertip(
            phototest_page,
            phototest_model,
            TrajectorySettings(max_lines=2),
            RenderSettings(frame_size=size, noise_sigma=0, lighting=False, finger_shadow=False),
        )
        frame = sim.frame(40)
        assert frame.image.shape == (size[1], size[0], 3)
        rx, ry = sim.reading_point_px
        p = frame.page_to_frame @ np.array([frame.pose.x, frame.pose.y, 1.0])
        assert math.hypot(p[0] / p[2] - rx, p[1] / p[2] - ry) < 1e-6
        # the true homography maps the page's pixels onto the view (paper vs ink agree)
        inv = np.linalg.inv(frame.page_to_frame)
        ys, xs = np.mgrid[20 : size[1] - 20 : 7, 20 : size[0] - 20 : 7]
        pts = inv @ np.stack([xs.ravel(), ys.ravel(), np.ones(xs.size)])
        px, py = (pts[:2] / pts[2]).round().astype(int)
        inside = (
            (px >= 0) & (py >= 0) & (px < phototest_page.shape[1]) & (py < phototest_page.shape[0])
        )
        page_vals = phototest_page[py[inside], px[inside], 1].astype(float)
        view_vals = frame.image[ys.ravel()[inside], xs.ravel()[inside], 1].astype(float)
        assert np.corrcoef(page_vals, view_vals)[0, 1] > 0.6


def test_shadow_lighting_and_blur_change_the_view(
    phototest_page: np.ndarray, phototest_model: PageModel
) -> None:
    plain = SimulatedFingertip(
        phototest_page,
        phototest_model,
        TrajectorySettings(max_lines=1),
        RenderSettings(noise_sigma=0, lighting=False, finger_shadow=False),
    ).frame(20)
    real = SimulatedFingertip(
        phototest_page, phototest_model, TrajectorySettings(max_lines=1), RenderSettings()
    ).frame(20)
    h = real.image.shape[0]
    bottom_plain = plain.image[int(0.9 * h) :, 140:180].mean()
    bottom_real = real.image[int(0.9 * h) :, 140:180].mean()
    assert bottom_real < 0.5 * bottom_plain  # the fingertip's shadow
