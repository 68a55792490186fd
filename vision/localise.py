"""Locating each fingertip frame on the page: tracking for speed, features for (re)localisation.

Tracking (the per-frame path, a few ms): the page's flat feature image is warped into the frame
through the predicted homography (constant velocity), corners of that rendering are followed into
the frame with pyramidal Lucas-Kanade, and RANSAC fits the correcting homography. Because every
frame is matched against the page itself, not the previous frame, errors never accumulate.

Relocalisation (start, and after a loss): ORB features of the frame are matched against the page's
ORB keypoints (near the last known place first, then the whole page), RANSAC fits a homography,
and one tracking step both verifies and refines it.

Both work on lighting-flattened images, so shadows, the finger and changing light matter little;
RANSAC drops the corners hidden by the finger.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from vision.image_io import to_gray
from vision.page_model import PageModel, flatten_lighting

WORK_WIDTH_PX = 320  # frames wider than this are located at this width (a 640x480 view is halved)
MIN_TRACK_INLIERS = 14
MIN_RELOC_INLIERS = 14
MAX_CORNERS = 64
MAX_HINTS = 3
NEAR_EVERY_N_FRAMES = 3
WHOLE_EVERY_N_FRAMES = 12


@dataclass(frozen=True)
class Location:
    """Where one frame is on the page."""

    frame_to_page: np.ndarray  # 3x3, frame px -> page px
    inliers: int
    method: str  # "track" or "relocalise"

    def to_page(self, x: float, y: float) -> tuple[float, float]:
        p = self.frame_to_page @ np.array([x, y, 1.0])
        return float(p[0] / p[2]), float(p[1] / p[2])

    @property
    def page_to_frame(self) -> np.ndarray:
        return np.linalg.inv(self.frame_to_page)


class Localiser:
    """Keeps track of where the camera is on one page, frame after frame."""

    def __init__(
        self,
        model: PageModel,
        work_width_px: int = WORK_WIDTH_PX,
        reading_point_frac: tuple[float, float] = (0.5, 0.45),
    ) -> None:
        self.reading_point_frac = reading_point_frac
        self.model = model
        self.features = model.features
        self.work_width_px = work_width_px
        self._orb = cv2.ORB.create(nfeatures=500, scaleFactor=1.2, nlevels=6, fastThreshold=10)
        self._matcher = cv2.BFMatcher(cv2.NORM_HAMMING)
        self._page_index: cv2.FlannBasedMatcher | None = None  # LSH over the whole page, lazily
        # G maps feature-image pixels to work-frame pixels; None when lost.
        self._g: np.ndarray | None = None
        self._g_prev: np.ndarray | None = None
        self._last_good: np.ndarray | None = None
        self._frames_lost = 0
        self._lk: dict[str, Any] = {
            "winSize": (13, 13),
            "maxLevel": 3,
            "criteria": (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 12, 0.05),
        }

    @property
    def tracking(self) -> bool:
        return self._g is not None

    def reset(self) -> None:
        """Forget the pose (a new page, or the reader put the page aside)."""
        self._g = self._g_prev = self._last_good = None

    def locate(
        self, frame: np.ndarray, hints: list[tuple[float, float]] | None = None
    ) -> Location | None:
        """Where this frame is on the page, or None when it cannot be placed.

        Args:
            frame: the camera's image (grey or BGR, any size).
            hints: page positions (page px) where the reading point probably is when tracking
                was lost, e.g. the start of the next line after a return sweep; tried first.
        """
        gray = to_gray(frame)
        w = gray.shape[1]
        k = 1.0
        if w > self.work_width_px:
            k = self.work_width_px / w
            gray = cv2.resize(gray, None, fx=k, fy=k, interpolation=cv2.INTER_AREA)
        work = flatten_lighting(gray)
        g: np.ndarray | None = None
        inliers = 0
        method = "track"
        if self._g is not None:
            g, inliers = self._track(work, self._predict())
            if g is None and self._g_prev is not None:
                g, inliers = self._track(work, self._g)  # the hand stopped or turned back
        if g is None:
            method = "relocalise"
            g, inliers = self._relocalise(work, hints or [])
        if g is None:
            self._g_prev = None
            self._g = None
            self._frames_lost += 1
            return None
        self._g_prev = self._g if method == "track" else None
        self._g = g
        self._last_good = g
        self._frames_lost = 0
        # frame px -> work px -> feature px -> page px
        to_work = np.diag([k, k, 1.0])
        to_page = np.diag([1 / self.features.scale, 1 / self.features.scale, 1.0])
        frame_to_page = to_page @ np.linalg.inv(g) @ to_work
        return Location(frame_to_page / frame_to_page[2, 2], inliers, method)

    def _predict(self) -> np.ndarray:
        assert self._g is not None
        if self._g_prev is None:
            return self._g
        motion = self._g @ np.linalg.inv(self._g_prev)  # last frame's motion, in the frame
        pred = motion @ self._g
        return pred / pred[2, 2]

    def _track(self, work: np.ndarray, g_pred: np.ndarray) -> tuple[np.ndarray | None, int]:
        h, w = work.shape[:2]
        rendered = cv2.warpPerspective(
            self.features.flat,
            g_pred,
            (w, h),
            flags=cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=230,
        )
        corners = self._corners_in_view(g_pred, w, h)
        if len(corners) < MIN_TRACK_INLIERS:
            return None, 0
        moved, status, _err = cv2.calcOpticalFlowPyrLK(rendered, work, corners, None, **self._lk)
        ok = status.ravel() == 1
        if int(ok.sum()) < MIN_TRACK_INLIERS:
            return None, 0
        src, dst = corners[ok], moved[ok]
        correction, mask = cv2.findHomography(src, dst, cv2.USAC_FAST, 2.5)
        if correction is None or mask is None:
            return None, 0
        inliers = int(mask.sum())
        if inliers < MIN_TRACK_INLIERS or inliers < 0.35 * len(src):
            return None, inliers
        g = correction @ g_pred
        g = g / g[2, 2]
        if not self._plausible(g, w, h):
            return None, inliers
        return g, inliers

    def _corners_in_view(self, g: np.ndarray, w: int, h: int) -> np.ndarray:
        """The page's corners that g puts inside the frame, in frame px (at most MAX_CORNERS)."""
        inv = np.linalg.inv(g)
        frame_corners = np.array([[0, 0, 1], [w, 0, 1], [w, h, 1], [0, h, 1]], np.float64).T
        page = inv @ frame_corners
        page = page[:2] / page[2]
        pts = self.features.corners_in(page[0].min(), page[1].min(), page[0].max(), page[1].max())
        if len(pts) == 0:
            return pts.reshape(-1, 1, 2)
        proj = cv2.perspectiveTransform(pts.reshape(-1, 1, 2), g).reshape(-1, 2)
        m = 6  # LK needs a margin around each point
        inside = (proj[:, 0] >= m) & (proj[:, 0] < w - m) & (proj[:, 1] >= m) & (proj[:, 1] < h - m)
        proj = proj[inside]
        if len(proj) > MAX_CORNERS:
            proj = proj[np.linspace(0, len(proj) - 1, MAX_CORNERS).astype(np.int64)]
        return np.ascontiguousarray(proj.reshape(-1, 1, 2), dtype=np.float32)

    def _relocalise(
        self, work: np.ndarray, hints: list[tuple[float, float]]
    ) -> tuple[np.ndarray | None, int]:
        h, w = work.shape[:2]
        n = self._frames_lost
        if self._last_good is not None:
            # Cheap first: the last pose moved to where the reader probably went (a few ms each).
            for hint in hints[:MAX_HINTS]:
                g, inliers = self._track(work, self._moved_to(self._last_good, hint, w, h))
                if g is not None:
                    return g, inliers
        # Feature matching costs tens of ms: near the last place every few lost frames, the
        # whole page less often, so a long loss never stalls the reader's stream of frames.
        near = (self._last_good is not None or bool(hints)) and n % NEAR_EVERY_N_FRAMES == 0
        whole = n % (WHOLE_EVERY_N_FRAMES if self._last_good is not None else 2) == 0
        if not (near or whole):
            return None, 0
        keypoints, descriptors = self._orb.detectAndCompute(work, None)
        if descriptors is None or len(keypoints) < MIN_RELOC_INLIERS:
            return None, 0
        frame_xy = np.array([kp.pt for kp in keypoints], dtype=np.float32)
        windows: list[np.ndarray | None] = []
        if near:
            windows.append(self._window_near(self._last_good, hints, w, h))
        if whole:
            windows.append(None)
        for window in windows:
            page_xy = self.features.keypoints_xy
            page_desc = self.features.descriptors
            if window is not None:
                if int(window.sum()) < MIN_RELOC_INLIERS:
                    continue
                page_xy, page_desc = page_xy[window], page_desc[window]
            found = self._match(work, descriptors, frame_xy, page_desc, page_xy, window is None)
            if found[0] is not None:
                return found
        return None, 0

    def _moved_to(self, g: np.ndarray, hint: tuple[float, float], w: int, h: int) -> np.ndarray:
        """The pose g shifted so that the reading point lands on a page position (page px)."""
        rx, ry = self.reading_point_frac[0] * w, self.reading_point_frac[1] * h
        s = self.features.scale
        p = g @ np.array([hint[0] * s, hint[1] * s, 1.0])
        dx, dy = rx - p[0] / p[2], ry - p[1] / p[2]
        return np.array([[1, 0, dx], [0, 1, dy], [0, 0, 1]], dtype=np.float64) @ g

    def _window_near(
        self, g: np.ndarray | None, hints: list[tuple[float, float]], w: int, h: int
    ) -> np.ndarray:
        """Page keypoints near the last place seen and near the hints."""
        s = self.features.scale
        places = [(x * s, y * s) for x, y in hints[:MAX_HINTS]]
        scale = 1.0  # the feature image is made at about the frame's print size
        if g is not None:
            centre = np.linalg.inv(g) @ np.array([w / 2, h / 2, 1.0])
            places.append((centre[0] / centre[2], centre[1] / centre[2]))
            scale = max(self._scale_of(g), 0.3)
        reach = 1.5 * max(w, h) / scale
        xy = self.features.keypoints_xy
        mask = np.zeros(len(xy), dtype=bool)
        for cx, cy in places:
            mask |= (np.abs(xy[:, 0] - cx) < reach) & (np.abs(xy[:, 1] - cy) < reach)
        return mask

    def _match(
        self,
        work: np.ndarray,
        descriptors: np.ndarray,
        frame_xy: np.ndarray,
        page_desc: np.ndarray,
        page_xy: np.ndarray,
        whole_page: bool,
    ) -> tuple[np.ndarray | None, int]:
        h, w = work.shape[:2]
        if whole_page:
            pairs = self._whole_page_index().knnMatch(descriptors, k=2)
        else:
            pairs = self._matcher.knnMatch(descriptors, page_desc, k=2)
        good = [p[0] for p in pairs if len(p) == 2 and p[0].distance < 0.85 * p[1].distance]
        if len(good) < MIN_RELOC_INLIERS:
            return None, 0
        src = page_xy[[m.trainIdx for m in good]]
        dst = frame_xy[[m.queryIdx for m in good]]
        g, mask = cv2.findHomography(src, dst, cv2.RANSAC, 4.0, maxIters=1000, confidence=0.995)
        if g is None or mask is None or int(mask.sum()) < MIN_RELOC_INLIERS:
            return None, 0
        g = g / g[2, 2]
        if not self._plausible(g, w, h):
            return None, 0
        # Verify and refine against the page itself: a wrong match cannot survive tracking.
        refined, inliers = self._track(work, g)
        return refined, inliers

    def _whole_page_index(self) -> cv2.FlannBasedMatcher:
        # Brute force over tens of thousands of page descriptors costs ~100 ms a frame; LSH
        # finds as many right matches in about a tenth of that.
        if self._page_index is None:
            index = cv2.FlannBasedMatcher(
                {"algorithm": 6, "table_number": 6, "key_size": 16, "multi_probe_level": 1},
                {"checks": 24},
            )
            index.add([self.features.descriptors])
            index.train()
            self._page_index = index
        return self._page_index

    def _plausible(self, g: np.ndarray, w: int, h: int) -> bool:
        scale = self._scale_of(g)
        if not 0.3 < scale < 3.5:
            return False
        a = g[:2, :2]
        if np.linalg.det(a) <= 0:
            return False  # a mirrored page
        sv = np.linalg.svd(a, compute_uv=False)
        if sv[1] <= 0 or sv[0] / sv[1] > 1.6:
            return False  # strong shear: not a camera looking down at paper
        if abs(g[2, 0]) * w + abs(g[2, 1]) * h > 0.6:
            return False
        centre = np.linalg.inv(g) @ np.array([w / 2, h / 2, 1.0])
        cx, cy = centre[0] / centre[2], centre[1] / centre[2]
        fh, fw = self.features.flat.shape[:2]
        margin = max(w, h) / scale
        return -margin < cx < fw + margin and -margin < cy < fh + margin

    @staticmethod
    def _scale_of(g: np.ndarray) -> float:
        return math.sqrt(abs(float(np.linalg.det(g[:2, :2]))))
