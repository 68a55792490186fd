"""Reading trajectories: where a reader's fingertip is on the page at each moment.

The finger moves along each line at the reading speed (one word every 60/wpm seconds, left edge
to left edge, following the words' centres so curved and sloping photographed lines are followed),
overshoots the line end, sweeps back to the next line's start, and sometimes lifts off the page
during the sweep. On top: hand tremor, slow vertical drift, rotation up to ±20° and height changes
(scale ±30%). The ground-truth word sequence is the page model's words in reading order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vision.page_model import PageModel


@dataclass(frozen=True)
class TrajectorySettings:
    reading_speed_wpm: float = 120.0
    jitter_frac: float = 0.06  # hand tremor, in text heights
    drift_frac: float = 0.3  # slow vertical drift, in line pitches (peak)
    rotation_deg: float = 20.0  # the finger's roll, peak
    height_change_frac: float = 0.3  # camera height: scale changes by up to this fraction
    sweep_s: float = 0.55  # return sweep to the next line
    pause_s: float = 0.2  # at the line end, before the sweep
    lift_every_lines: int = 9  # lift the finger off the page during every n-th sweep; 0: never
    max_lines: int = 0  # 0: the whole page
    seed: int = 1


@dataclass(frozen=True)
class Pose:
    """The true state of the fingertip at one moment."""

    x: float  # reading point on the page, page pixels
    y: float
    angle_deg: float
    height: float  # 1.0 = the calibrated reading height; >1 further away (smaller print)
    phase: str  # "read", "line_end", "sweep", "lift"
    line: int  # line being read (or swept to)
    word_id: int | None  # word the reader means to be on


@dataclass
class _Segment:
    t0: float
    t1: float
    kind: str
    line: int
    xs: np.ndarray  # x knots (page px) at times ts
    ts: np.ndarray
    path_x: np.ndarray  # the path's y as a function of x (word centres)
    path_y: np.ndarray
    y_from: float = 0.0
    y_to: float = 0.0


class ReadingTrajectory:
    """A planned reading of a page: poses at any time, and the words in the order read."""

    def __init__(self, model: PageModel, settings: TrajectorySettings) -> None:
        self.model = model
        self.settings = settings
        self._rng = np.random.default_rng(settings.seed)
        self.segments: list[_Segment] = []
        self.word_sequence: list[int] = []
        self.word_entry_s: dict[int, float] = {}
        self._line_angle: list[float] = []
        self._line_height: list[float] = []
        self._line_drift_phase: list[float] = []
        self._plan()
        self.duration_s = self.segments[-1].t1 if self.segments else 0.0
        # tremor: a few incommensurate sines around 6-10 Hz
        self._tremor = [
            (
                self._rng.uniform(5.5, 10.5),
                self._rng.uniform(0, 2 * math.pi),
                self._rng.uniform(0.5, 1),
            )
            for _ in range(6)
        ]

    def _plan(self) -> None:
        model, s = self.model, self.settings
        lines = [ln for ln in model.lines if ln.word_ids]
        if s.max_lines:
            lines = lines[: s.max_lines]
        word_s = 60.0 / s.reading_speed_wpm
        th = model.text_height_px
        t = 0.3  # the finger settles on the first word before reading
        for n, line in enumerate(lines):
            self._line_angle.append(float(self._rng.uniform(-s.rotation_deg, s.rotation_deg)))
            self._line_height.append(
                float(self._rng.uniform(1 - s.height_change_frac, 1 + s.height_change_frac))
            )
            self._line_drift_phase.append(float(self._rng.uniform(0, 2 * math.pi)))
            words = [model.words[w] for w in line.word_ids]
            px = np.array([w.box.cx for w in words])
            py = np.array([w.box.cy for w in words])
            start_x = words[0].box.x - 0.6 * th
            knots_x = [start_x] + [w.box.x + 0.15 * min(w.box.w, th) for w in words]
            knots_x.append(words[-1].box.x2 + 0.2 * th)
            knots_t = [t, t + 0.25] + [t + 0.25 + word_s * (i + 1) for i in range(len(words))]
            for wid, te in zip(line.word_ids, knots_t[1:], strict=False):
                self.word_sequence.append(wid)
                self.word_entry_s[wid] = te
            t_end = knots_t[-1]
            self.segments.append(
                _Segment(t, t_end, "read", n, np.array(knots_x), np.array(knots_t), px, py)
            )
            end_x = words[-1].box.x2 + 1.2 * th
            self.segments.append(
                _Segment(
                    t_end,
                    t_end + s.pause_s,
                    "line_end",
                    n,
                    np.array([knots_x[-1], end_x]),
                    np.array([t_end, t_end + s.pause_s]),
                    px,
                    py,
                )
            )
            t = t_end + s.pause_s
            if n + 1 < len(lines):
                nxt = lines[n + 1]
                first = model.words[nxt.word_ids[0]]
                lift = bool(s.lift_every_lines) and (n + 1) % s.lift_every_lines == 0
                sweep = _Segment(
                    t,
                    t + s.sweep_s * (2.0 if lift else 1.0),
                    "lift" if lift else "sweep",
                    n + 1,
                    np.array([end_x, first.box.x - 0.6 * th]),
                    np.array([t, t + s.sweep_s * (2.0 if lift else 1.0)]),
                    px,
                    py,
                    y_from=float(py[-1]),
                    y_to=float(first.box.cy),
                )
                self.segments.append(sweep)
                t = sweep.t1

    def pose_at(self, t_s: float) -> Pose:
        """Where the reading point is at time t_s (clamped to the reading)."""
        s, model = self.settings, self.model
        seg = self._segment_at(t_s)
        th = model.text_height_px
        if seg.kind in ("sweep", "lift"):
            u = (t_s - seg.t0) / max(seg.t1 - seg.t0, 1e-6)
            ease = 0.5 - 0.5 * math.cos(math.pi * min(max(u, 0.0), 1.0))
            x = seg.xs[0] + (seg.xs[1] - seg.xs[0]) * ease
            y = seg.y_from + (seg.y_to - seg.y_from) * ease
            a0 = self._line_angle[seg.line - 1]
            a1 = self._line_angle[seg.line]
            h0 = self._line_height[seg.line - 1]
            h1 = self._line_height[seg.line]
            angle = a0 + (a1 - a0) * ease
            height = h0 + (h1 - h0) * ease
            if seg.kind == "lift":
                height *= 1.0 + 1.5 * math.sin(math.pi * u)  # up off the page and back
            word = None
        else:
            x = float(np.interp(t_s, seg.ts, seg.xs))
            y = float(np.interp(x, seg.path_x, seg.path_y))
            ramp = min(1.0, (t_s - seg.t0) / 1.5) if seg.kind == "read" else 1.0
            drift = (
                s.drift_frac
                * model.line_pitch_px
                * ramp
                * math.sin(2 * math.pi * (t_s - seg.t0) / 3.1 + self._line_drift_phase[seg.line])
            )
            y += drift
            angle = self._line_angle[seg.line] + 2.0 * math.sin(2 * math.pi * t_s / 2.3)
            height = self._line_height[seg.line]
            word = self._word_at(seg, t_s)
        tremor_x = sum(a * math.sin(2 * math.pi * f * t_s + p) for f, p, a in self._tremor[:3])
        tremor_y = sum(a * math.sin(2 * math.pi * f * t_s + p) for f, p, a in self._tremor[3:])
        x += s.jitter_frac * th * tremor_x / 2
        y += s.jitter_frac * th * tremor_y / 2
        return Pose(x, y, angle, height, seg.kind, seg.line, word)

    def _segment_at(self, t_s: float) -> _Segment:
        for seg in self.segments:
            if t_s < seg.t1:
                return seg
        return self.segments[-1]

    def _word_at(self, seg: _Segment, t_s: float) -> int | None:
        if seg.kind != "read":
            return None
        line = [ln for ln in self.model.lines if ln.word_ids][seg.line]
        k = int(np.searchsorted(seg.ts, t_s, side="right")) - 2
        if 0 <= k < len(line.word_ids):
            return line.word_ids[k]
        return None


def plan_reading(model: PageModel, settings: TrajectorySettings | None = None) -> ReadingTrajectory:
    """Plan a reading of the whole page (or its first ``max_lines`` lines)."""
    return ReadingTrajectory(model, settings or TrajectorySettings())
