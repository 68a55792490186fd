"""Following the reader's finger: the word under the reading point, and cues to stay on the line.

Each frame goes through the quality gate, is located on the page (:mod:`vision.localise`), and
the calibrated reading point is mapped into the page. The follower keeps to the line being read
(a drift above or below it is a cue, not a change of line), announces each word as the point
enters it, and says when the line ends, the next line starts, and when tracking is lost and found
again. Fast backward movement is a return sweep: the words it crosses are not announced.
Words the page's OCR was unsure of are read again, once, from the close view's sharper crop.
"""

from __future__ import annotations

import enum
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import cv2
import numpy as np

from vision.localise import Localiser, Location
from vision.page_model import Line, PageModel
from vision.quality import QualityGate

WordReader = Callable[[np.ndarray], tuple[str, float]]


class FollowKind(enum.StrEnum):
    """What a follow event is: a word reached, or a cue about the finger and the line."""

    WORD = "word"
    LINE_END = "line_end"
    NEXT_LINE = "next_line"
    LINE_JUMP = "line_jump"
    DRIFT_ABOVE = "drift_above"
    DRIFT_BELOW = "drift_below"
    ON_LINE = "on_line"
    LOST = "lost"
    RECOVERED = "recovered"


WORD = FollowKind.WORD
LINE_END = FollowKind.LINE_END
NEXT_LINE = FollowKind.NEXT_LINE
LINE_JUMP = FollowKind.LINE_JUMP
DRIFT_ABOVE = FollowKind.DRIFT_ABOVE
DRIFT_BELOW = FollowKind.DRIFT_BELOW
ON_LINE = FollowKind.ON_LINE
LOST = FollowKind.LOST
RECOVERED = FollowKind.RECOVERED
EVENT_KINDS = tuple(FollowKind)


@dataclass(frozen=True)
class FollowEvent:
    """Something the reader should perceive: a word, or a cue."""

    kind: FollowKind
    frame_index: int
    t_s: float
    word_id: int | None = None
    text: str | None = None
    line: int | None = None
    conf: float | None = None
    source: str | None = None  # "page" (the page's OCR) or "close_view" (re-read up close)

    def as_json(self) -> dict[str, object]:
        doc: dict[str, object] = {
            "event": self.kind.value,
            "frame": self.frame_index,
            "t_s": round(self.t_s, 3),
        }
        for key in ("word_id", "text", "line", "source"):
            value = getattr(self, key)
            if value is not None:
                doc[key] = value
        if self.conf is not None:
            doc["conf"] = round(self.conf, 1)
        return doc


@dataclass(frozen=True)
class FollowSettings:
    reading_point_frac: tuple[float, float] = (0.5, 0.45)  # calibrated, fraction of the frame
    drift_start_frac: float = 0.32  # of the line pitch, away from the line's centre
    drift_end_frac: float = 0.2
    hysteresis_frac: float = 0.12  # of the text height: how far into a word before it counts
    sweep_speed_text_h_per_s: float = 25.0  # moving back faster than this is a return sweep
    crossing_speed_text_h_per_s: float = 10.0  # moving up or down faster: changing lines
    line_switch_dwell_s: float = 0.45
    lost_after_s: float = 0.4
    lost_after_line_end_s: float = 1.6  # a return sweep blurs the view for about half a second
    unsure_conf: float = 70.0
    reread_dwell_s: float = 0.25  # a word behind the current one counts after this long on it
    max_skipped_words: int = 3  # words passed over while frames were dropped are still announced


@dataclass
class FollowStats:
    frames: int = 0
    dropped: dict[str, int] = field(default_factory=dict)
    located: int = 0
    relocalised: int = 0
    close_view_reads: int = 0


class Follower:
    """Turns fingertip frames into reading events for one page."""

    def __init__(
        self,
        model: PageModel,
        settings: FollowSettings | None = None,
        word_reader: WordReader | None = None,
        gate: QualityGate | None = None,
    ) -> None:
        self.model = model
        self.settings = settings or FollowSettings()
        self.localiser = Localiser(model, reading_point_frac=self.settings.reading_point_frac)
        self.gate = gate or QualityGate()
        self.word_reader = word_reader
        self.stats = FollowStats()
        self.last_location: Location | None = None
        self.frame_location: Location | None = None  # this frame's, None when not located
        self.last_point: tuple[float, float] | None = None  # reading point on the page, page px
        self._pitch = model.line_pitch_px
        self._th = model.text_height_px
        self._line: Line | None = None
        self._word: int | None = None
        self._prev_word: int | None = None
        self._line_end_said = False
        self._drift: FollowKind | None = None
        self._other_line: tuple[int, float] | None = None  # (line index, since t_s)
        self._last_seen_s: float | None = None
        self._lost_said = False
        self._vx = 0.0  # the reading point's speed on the page, page px/s (smoothed)
        self._vy = 0.0
        self._prev_t: float | None = None
        self._back_word: tuple[int, float] | None = None
        self._close_text: dict[int, tuple[str, float] | None] = {}

    def process(self, frame: object, t_s: float, index: int | None = None) -> list[FollowEvent]:
        """The events one frame causes (often none). Never raises on a bad frame."""
        idx = self.stats.frames if index is None else index
        self.stats.frames += 1
        events: list[FollowEvent] = []
        judgement = self.gate.judge(frame)
        location = None
        if judgement.ok:
            assert isinstance(frame, np.ndarray)
            location = self.localiser.locate(frame, self._hints())
        else:
            key = judgement.verdict.value
            self.stats.dropped[key] = self.stats.dropped.get(key, 0) + 1
        self.frame_location = location
        if location is None:
            self._check_lost(idx, t_s, events)
            return events
        assert isinstance(frame, np.ndarray)
        self.stats.located += 1
        if location.method == "relocalise":
            self.stats.relocalised += 1
        if self._lost_said:
            self._lost_said = False
            events.append(FollowEvent(RECOVERED, idx, t_s, line=self._line_index()))
        h, w = frame.shape[:2]
        rx, ry = self.settings.reading_point_frac
        x, y = location.to_page(rx * w, ry * h)
        if location.method == "relocalise":
            self._vx, self._vy, self._prev_t = 0.0, 0.0, t_s  # no speed across a gap in tracking
        else:
            self._update_velocity(x, y, t_s)
        self.last_location, self.last_point, self._last_seen_s = location, (x, y), t_s
        self._follow_line(x, y, idx, t_s, events)
        self._follow_word(x, idx, t_s, frame, location, events)
        return events

    # -- lines ---------------------------------------------------------------------------------

    def _follow_line(
        self, x: float, y: float, idx: int, t_s: float, events: list[FollowEvent]
    ) -> None:
        s = self.settings
        near = self.model.lines_near(x, y, reach_px=0.6 * self._pitch)
        nearest = near[0] if near else None
        if self._line is None:
            if nearest is not None and abs(nearest.centre_y(x) - y) < 0.5 * self._pitch:
                self._start_line(nearest, idx, t_s, events)
            return
        current = self._line
        if nearest is not None and nearest.index != current.index:
            clearly_on = abs(nearest.centre_y(x) - y) < 0.3 * self._pitch
            at_start = x < self.model.words[nearest.word_ids[0]].box.x2 + self._th
            far_from_current = abs(self._centre_of(current, x) - y) > 1.5 * self._pitch or not (
                current.box.x - self._pitch <= x <= current.box.x2 + 2 * self._pitch
            )
            if clearly_on:
                if self._other_line is None or self._other_line[0] != nearest.index:
                    self._other_line = (nearest.index, t_s)
                dwelt = t_s - self._other_line[1] >= s.line_switch_dwell_s
                # Straight onto a line's start only where a reader goes next: the following
                # line, or any line once this one is done; elsewhere staying there decides.
                expected = nearest.index == current.index + 1 or self._line_end_said
                if (at_start and expected) or dwelt or far_from_current:
                    self._start_line(nearest, idx, t_s, events)
                    return
        else:
            self._other_line = None
        self._check_drift(x, y, idx, t_s, events)

    def _start_line(self, line: Line, idx: int, t_s: float, events: list[FollowEvent]) -> None:
        previous = self._line
        self._line = line
        self._word = None
        self._line_end_said = False
        self._other_line = None
        self._drift = None
        if previous is not None and line.index == previous.index + 1:
            events.append(FollowEvent(NEXT_LINE, idx, t_s, line=line.index))
        else:
            events.append(FollowEvent(LINE_JUMP, idx, t_s, line=line.index))

    def _centre_of(self, line: Line, x: float) -> float:
        """The line's centre at x, following its words (photographed lines curve)."""
        return line.centre_y(x)

    def _check_drift(
        self, x: float, y: float, idx: int, t_s: float, events: list[FollowEvent]
    ) -> None:
        assert self._line is not None
        s = self.settings
        if self._line_end_said:
            return  # past the line end the finger heads for the next line: not a drift
        dy = y - self._centre_of(self._line, x)
        if self._drift is None and abs(dy) > s.drift_start_frac * self._pitch:
            self._drift = DRIFT_ABOVE if dy < 0 else DRIFT_BELOW
            events.append(FollowEvent(self._drift, idx, t_s, line=self._line.index))
        elif self._drift is not None and abs(dy) < s.drift_end_frac * self._pitch:
            self._drift = None
            events.append(FollowEvent(ON_LINE, idx, t_s, line=self._line.index))

    # -- words ---------------------------------------------------------------------------------

    def _follow_word(
        self,
        x: float,
        idx: int,
        t_s: float,
        frame: np.ndarray,
        location: Location,
        events: list[FollowEvent],
    ) -> None:
        line = self._line
        if line is None:
            return
        s = self.settings
        last = line.word_ids[-1]
        past_end = x > self.model.words[last].box.x2 + 0.5 * self._th
        if self._word == last and not self._line_end_said and past_end:
            self._line_end_said = True
            events.append(FollowEvent(LINE_END, idx, t_s, line=line.index))
        wid = self.model.word_in_line_at(line, x, margin_px=-s.hysteresis_frac * self._th)
        if wid is None or wid == self._word:
            return
        if self._vx < -s.sweep_speed_text_h_per_s * self._th:
            self._back_word = None
            return  # a return sweep
        if abs(self._vy) > s.crossing_speed_text_h_per_s * self._th:
            return  # crossing lines on the way to another line, not reading this one
        if self._word is None and self._vx < 0 and wid != line.word_ids[0]:
            # Just arrived on this line and still moving left: the end of the return sweep,
            # slowing down over the line's first words on the way to its start. Reading
            # starts where the finger turns (or at the first word), not on the way there.
            return
        if self._is_behind(wid, line):
            # Going back over a word: the start of a return sweep, or a deliberate re-read.
            # Only a short stay on it says which.
            if self._back_word is None or self._back_word[0] != wid:
                self._back_word = (wid, t_s)
                return
            if t_s - self._back_word[1] < s.reread_dwell_s:
                return
        self._back_word = None
        to_say = [wid]
        if self._word is not None and self._vx >= 0:
            pos = line.word_ids.index(wid)
            before = line.word_ids.index(self._word) if self._word in line.word_ids else pos
            if 1 < pos - before <= s.max_skipped_words + 1:
                to_say = list(line.word_ids[before + 1 : pos + 1])
        for w in to_say:
            text, conf, source = self._text_of(w, frame, location)
            events.append(FollowEvent(WORD, idx, t_s, w, text, line.index, conf, source))
        self._prev_word, self._word = self._word, wid

    def _is_behind(self, wid: int, line: Line) -> bool:
        current = self._word
        if current is None or current not in line.word_ids:
            return False
        return line.word_ids.index(wid) < line.word_ids.index(current)

    def _text_of(self, wid: int, frame: np.ndarray, location: Location) -> tuple[str, float, str]:
        word = self.model.words[wid]
        if self.word_reader is None or word.conf >= self.settings.unsure_conf:
            return word.text, word.conf, "page"
        if wid not in self._close_text:
            crop = self._crop(wid, frame, location)
            if crop is None:
                return word.text, word.conf, "page"
            self.stats.close_view_reads += 1
            text, conf = self.word_reader(crop)
            text = text.strip()
            self._close_text[wid] = (text, conf) if text and conf > word.conf else None
        better = self._close_text[wid]
        if better is None:
            return word.text, word.conf, "page"
        return better[0], better[1], "close_view"

    def _crop(self, wid: int, frame: np.ndarray, location: Location) -> np.ndarray | None:
        """The word, rectified, from the close view (sharper than the page's distant shot)."""
        b = self.model.words[wid].box
        pad = 0.25 * b.h
        corners = np.array(
            [
                [b.x - pad, b.y - pad],
                [b.x2 + pad, b.y - pad],
                [b.x2 + pad, b.y2 + pad],
                [b.x - pad, b.y2 + pad],
            ],
            np.float32,
        )
        to_frame = location.page_to_frame
        in_frame = cv2.perspectiveTransform(corners.reshape(-1, 1, 2), to_frame).reshape(-1, 2)
        h, w = frame.shape[:2]
        if (in_frame < 0).any() or (in_frame[:, 0] >= w).any() or (in_frame[:, 1] >= h).any():
            return None  # not wholly in view yet
        # Keep the close view's own resolution: letters at least 32 px tall for Tesseract.
        height_in_frame = float(np.linalg.norm(in_frame[3] - in_frame[0]))
        k = max(height_in_frame, 32.0) / (b.h + 2 * pad)
        out_w, out_h = round((b.w + 2 * pad) * k), round((b.h + 2 * pad) * k)
        target = np.array([[0, 0], [out_w, 0], [out_w, out_h], [0, out_h]], np.float32)
        warp = cv2.getPerspectiveTransform(in_frame.astype(np.float32), target)
        return cv2.warpPerspective(frame, warp, (out_w, out_h), flags=cv2.INTER_CUBIC)

    # -- losing and finding the page -----------------------------------------------------------

    def _check_lost(self, idx: int, t_s: float, events: list[FollowEvent]) -> None:
        if self._lost_said or self._last_seen_s is None:
            return
        s = self.settings
        limit = s.lost_after_line_end_s if self._line_end_said else s.lost_after_s
        if t_s - self._last_seen_s >= limit:
            self._lost_said = True
            events.append(FollowEvent(LOST, idx, t_s, line=self._line_index()))

    def _hints(self) -> list[tuple[float, float]]:
        """Where the reading point probably is while tracking is lost: next line start first."""
        if self.localiser.tracking:
            return []
        if self._line is None:
            # Not found yet: readers start at the top of the page.
            starts = [self.model.words[ln.word_ids[0]].box for ln in self.model.lines[:3]]
            return [(b.x + 0.3 * self._th, b.cy) for b in starts]
        hints = []
        lines = self.model.lines
        for n in (self._line.index + 1, self._line.index):
            if 0 <= n < len(lines):
                first = self.model.words[lines[n].word_ids[0]].box
                hints.append((first.x + 0.3 * self._th, first.cy))
        if self.last_point is not None:
            hints.insert(0 if not self._line_end_said else len(hints), self.last_point)
        return hints

    def _line_index(self) -> int | None:
        return self._line.index if self._line is not None else None

    def _update_velocity(self, x: float, y: float, t_s: float) -> None:
        if self.last_point is not None and self._prev_t is not None and t_s > self._prev_t:
            dt = t_s - self._prev_t
            self._vx = 0.5 * self._vx + 0.5 * (x - self.last_point[0]) / dt
            self._vy = 0.5 * self._vy + 0.5 * (y - self.last_point[1]) / dt
        self._prev_t = t_s


def follow_frames(
    follower: Follower, frames: list[tuple[np.ndarray, float]]
) -> tuple[list[FollowEvent], list[float]]:
    """Run frames through a follower; the events and each frame's processing time in ms."""
    events: list[FollowEvent] = []
    times_ms: list[float] = []
    for i, (frame, t_s) in enumerate(frames):
        t0 = time.perf_counter()
        events.extend(follower.process(frame, t_s, i))
        times_ms.append((time.perf_counter() - t0) * 1000)
    return events, times_ms
