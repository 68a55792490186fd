"""The page model: what the fingertip camera's distant shot of a page tells the follower.

From one whole-page image (a distant shot, a PTZ mosaic, a scan or a photo) the page is read once
with :func:`vision.read_page.read_page`; the model keeps the words in reading order with their
boxes and confidence, the lines they sit on, and the features that locate close views on the page
(a lighting-flattened grey page at a feature scale and its ORB keypoints). OCR never runs again on
the per-frame path; only unsure words are re-read from a close view (see :mod:`vision.follow`).
"""

from __future__ import annotations

import bisect
import contextlib
import logging
import multiprocessing
import os
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

from vision.boxes import Box, Word
from vision.errors import BadImage, VisionError
from vision.image_io import to_gray
from vision.ocr.base import OcrEngine
from vision.read_page import PageReading

log = logging.getLogger(__name__)

# Close views are located on a copy of the page scaled so that text is this tall: about what a
# 320x240 fingertip frame sees, so ORB and optical flow compare like with like.
FEATURE_TEXT_HEIGHT_PX = 24.0
MIN_FEATURE_SCALE = 0.2
MAX_FEATURE_SCALE = 2.0
# Tesseract reads pictures, packaging art and page edges as junk words with low confidence; on
# the shared photos nearly every word under 50 is junk, while real print scores above 80. Words
# between MIN_WORD_CONF and the follower's unsure level are re-read from close views.
MIN_WORD_CONF = 50.0
MIN_HEIGHT_FRAC = 0.4  # of the median word height: specks and fragments, not print
ORB_FEATURES_PER_MEGAPIXEL = 6000
MAX_ORB_FEATURES = 40000


class PageModelError(VisionError):
    """The page holds nothing the follower can use (no words, no features)."""


@dataclass(frozen=True)
class Line:
    """One line of print: its words (ids into ``PageModel.words``) left to right."""

    index: int
    word_ids: tuple[int, ...]
    box: Box
    height_px: float
    # The line's centre runs through its words' centres: photographed lines slope and curve.
    centres_x: tuple[float, ...]
    centres_y: tuple[float, ...]

    def centre_y(self, x: float) -> float:
        """The line's centre at x: through its words' centres, flat beyond its ends."""
        return float(np.interp(x, self.centres_x, self.centres_y))


@dataclass
class PageFeatures:
    """Everything used to locate a close view: a flat grey page and its ORB keypoints."""

    scale: float  # feature-image pixels per page pixel
    flat: np.ndarray  # uint8, lighting flattened, at ``scale``
    keypoints_xy: np.ndarray  # (N, 2) float32, feature-image pixels
    descriptors: np.ndarray  # (N, 32) uint8
    corners_xy: np.ndarray  # (M, 2) float32: corners good to track, feature-image pixels
    cell_px: int = 64  # corners are bucketed in cells this big, for quick look-up by area
    cell_start: np.ndarray = field(default_factory=lambda: np.zeros(1, np.int64))
    cells_per_row: int = 1

    def __post_init__(self) -> None:
        h, w = self.flat.shape[:2]
        self.cells_per_row = w // self.cell_px + 1
        rows = h // self.cell_px + 1
        cell = self._cell_of(self.corners_xy)
        order = np.argsort(cell, kind="stable")
        self.corners_xy = self.corners_xy[order]
        self.cell_start = np.searchsorted(cell[order], np.arange(rows * self.cells_per_row + 1))

    def _cell_of(self, xy: np.ndarray) -> np.ndarray:
        col = (xy[:, 0] // self.cell_px).astype(np.int64)
        row = (xy[:, 1] // self.cell_px).astype(np.int64)
        return row * self.cells_per_row + col

    def corners_in(self, x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
        """Corners in a rectangle of the feature image (whole cells, so a little more)."""
        h, w = self.flat.shape[:2]
        c0 = int(max(0, x0) // self.cell_px)
        c1 = int(min(w - 1, max(0, x1)) // self.cell_px)
        r0 = int(max(0, y0) // self.cell_px)
        r1 = int(min(h - 1, max(0, y1)) // self.cell_px)
        if c1 < c0 or r1 < r0:
            return np.zeros((0, 2), np.float32)
        parts = [
            self.corners_xy[
                self.cell_start[r * self.cells_per_row + c0] : self.cell_start[
                    r * self.cells_per_row + c1 + 1
                ]
            ]
            for r in range(r0, r1 + 1)
        ]
        return np.concatenate(parts) if parts else np.zeros((0, 2), np.float32)


@dataclass
class PageModel:
    """Words, lines and reading order of one page, plus the features that locate close views."""

    shape: tuple[int, int]  # page image (height, width) in pixels
    words: list[Word]
    lines: list[Line]
    text_height_px: float
    features: PageFeatures
    line_of_word: list[int] = field(default_factory=list)
    _line_tops: list[float] = field(default_factory=list, repr=False)

    def __post_init__(self) -> None:
        self.line_of_word = [0] * len(self.words)
        for line in self.lines:
            for wid in line.word_ids:
                self.line_of_word[wid] = line.index
        self._line_tops = [ln.box.y for ln in self.lines]

    @property
    def reading_order(self) -> list[int]:
        """Word ids in reading order (lines in order, each left to right)."""
        return [wid for line in self.lines for wid in line.word_ids]

    @property
    def line_pitch_px(self) -> float:
        """Typical distance between neighbouring lines' centres."""
        gaps = []
        for a, b in zip(self.lines, self.lines[1:], strict=False):
            gap = b.box.cy - a.box.cy
            if 0.8 * self.text_height_px < gap < 4 * self.text_height_px:
                gaps.append(gap)
        return float(np.median(gaps)) if gaps else 1.6 * self.text_height_px

    def lines_near(self, x: float, y: float, reach_px: float) -> list[Line]:
        """Lines whose span covers x and whose centre is within reach_px of y, nearest first.

        A line covers x from half a text height before its first word to half after its last,
        so a line that stops short (a heading, the end of a paragraph) is not taken for the one
        beside it; the distance is to the line's centre at x (lines slope in photographs).
        """
        side = 0.5 * self.text_height_px
        found = []
        for line in self.lines:
            b = line.box
            if b.x - side <= x <= b.x2 + side and b.y - reach_px <= y <= b.y2 + reach_px:
                found.append((abs(line.centre_y(x) - y), line))
        found.sort(key=lambda pair: pair[0])
        return [line for _, line in found]

    def word_in_line_at(self, line: Line, x: float, margin_px: float = 0.0) -> int | None:
        """The id of the word of ``line`` whose horizontal span holds x (within margin_px)."""
        lefts = [self.words[wid].box.x for wid in line.word_ids]
        i = bisect.bisect_right(lefts, x + margin_px) - 1
        if i < 0:
            return None
        wid = line.word_ids[i]
        box = self.words[wid].box
        if box.x - margin_px <= x < box.x2 + margin_px:
            return wid
        return None


def flatten_lighting(gray: np.ndarray) -> np.ndarray:
    """Divide out slow changes of light (shadows, vignetting, uneven lamps): paper becomes ~230."""
    h, w = gray.shape[:2]
    small = cv2.resize(gray, (max(4, w // 16), max(4, h // 16)), interpolation=cv2.INTER_AREA)
    # Paper is the brightest thing around; a max filter finds it under the ink, a blur smooths it.
    small = cv2.dilate(small, np.ones((3, 3), np.uint8))
    small = cv2.blur(small, (5, 5))
    background = cv2.resize(small, (w, h), interpolation=cv2.INTER_LINEAR)
    return cv2.divide(gray, np.maximum(background, 1), scale=230)


def page_features(gray: np.ndarray, text_height_px: float) -> PageFeatures:
    """A lighting-flattened page at the feature scale and its ORB keypoints."""
    scale = float(
        np.clip(
            FEATURE_TEXT_HEIGHT_PX / max(text_height_px, 1.0), MIN_FEATURE_SCALE, MAX_FEATURE_SCALE
        )
    )
    interp = cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR
    resized = cv2.resize(gray, None, fx=scale, fy=scale, interpolation=interp)
    flat = flatten_lighting(resized)
    megapixels = flat.size / 1e6
    n = int(min(MAX_ORB_FEATURES, max(2000, ORB_FEATURES_PER_MEGAPIXEL * megapixels)))
    orb = cv2.ORB.create(nfeatures=n, scaleFactor=1.2, nlevels=6, fastThreshold=12)
    keypoints, descriptors = orb.detectAndCompute(flat, None)
    if descriptors is None or len(keypoints) < 20:
        raise PageModelError("the page has too little texture to locate close views on it")
    xy = np.array([kp.pt for kp in keypoints], dtype=np.float32)
    corners = cv2.goodFeaturesToTrack(
        flat, maxCorners=200000, qualityLevel=0.02, minDistance=9, blockSize=5
    )
    corners_xy = (
        corners.reshape(-1, 2).astype(np.float32)
        if corners is not None
        else np.zeros((0, 2), np.float32)
    )
    return PageFeatures(scale, flat, xy, descriptors, corners_xy)


def model_from_reading(image: np.ndarray, reading: PageReading) -> PageModel:
    """Build the page model from a page image and its reading (words in Tesseract's order)."""
    if image is None or image.size == 0:
        raise BadImage("the page image is empty")
    gray = to_gray(image)
    kept = [
        w
        for w in reading.words
        if w.conf >= MIN_WORD_CONF and any(ch.isalnum() for ch in w.text) and w.box.area > 0
    ]
    if not kept:
        raise PageModelError("no words were found on the page")
    text_h = float(np.median([w.box.h for w in kept]))
    # Tesseract's line numbers follow its reading order (columns, blocks); keep that order.
    order: list[int] = []
    groups: dict[int, list[Word]] = {}
    for w in kept:
        if w.box.h > 4 * text_h or w.box.h < MIN_HEIGHT_FRAC * text_h:
            continue  # a picture or a rule, or a speck, read as a word
        if w.line not in groups:
            groups[w.line] = []
            order.append(w.line)
        groups[w.line].append(w)
    rows = _merge_fragments([sorted(groups[n], key=lambda w: w.box.x) for n in order], text_h)
    words: list[Word] = []
    lines: list[Line] = []
    for members in rows:
        ids = []
        for w in members:
            ids.append(len(words))
            words.append(Word(w.text, w.box, w.conf, len(lines)))
        box = members[0].box
        for w in members[1:]:
            box = box.union(w.box)
        xs = tuple(float(w.box.cx) for w in members)
        ys = tuple(float(w.box.cy) for w in members)
        heights = [w.box.h for w in members]
        lines.append(
            Line(
                len(lines),
                tuple(ids),
                box,
                float(np.median(heights)),
                xs,
                ys,
            )
        )
    return PageModel(
        shape=(gray.shape[0], gray.shape[1]),
        words=words,
        lines=lines,
        text_height_px=text_h,
        features=page_features(gray, text_h),
    )


def _overlap_fraction(a: Box, b: Box) -> float:
    """How much of box a lies inside box b."""
    w = min(a.x2, b.x2) - max(a.x, b.x)
    h = min(a.y2, b.y2) - max(a.y, b.y)
    return max(0, w) * max(0, h) / max(a.area, 1)


def _merge_fragments(rows: list[list[Word]], text_h: float) -> list[list[Word]]:
    """Join the pieces of one printed line that Tesseract put in different blocks.

    On photographed, curled pages Tesseract often splits a line and lists the tail (or a stray
    letter inside another word) elsewhere in its reading order; a finger reads them as one line.
    """
    # a small "word" lying mostly inside a bigger word of another line is a misread fragment
    boxes = [(i, w) for i, row in enumerate(rows) for w in row]
    kept_rows: list[list[Word]] = []
    for i, row in enumerate(rows):
        kept = [
            w
            for w in row
            if not any(
                j != i and o.box.area > w.box.area and _overlap_fraction(w.box, o.box) > 0.5
                for j, o in boxes
            )
        ]
        if kept:
            kept_rows.append(kept)
    merged = True
    while merged:
        merged = False
        for a in kept_rows:
            for b in kept_rows:
                if a is b or not a or not b:
                    continue
                gap = b[0].box.x - a[-1].box.x2
                rise = abs(b[0].box.cy - a[-1].box.cy)
                follows = -0.3 * text_h <= gap <= 3 * text_h and rise < 0.6 * text_h
                # or two halves of one row with their words interleaved
                overlap = min(a[-1].box.x2, b[-1].box.x2) - max(a[0].box.x, b[0].box.x)
                level = abs(np.median([w.box.cy for w in a]) - np.median([w.box.cy for w in b]))
                interleaved = overlap > 0 and level < 0.5 * text_h and a is not b
                if follows or interleaved:
                    a.extend(b)
                    a.sort(key=lambda w: w.box.x)
                    b.clear()
                    merged = True
    return [row for row in kept_rows if row]


def build_page_model(image: np.ndarray, engine: OcrEngine) -> PageModel:
    """Read a whole-page image once and build its page model."""
    from vision.read_page import read_page

    return model_from_reading(image, read_page(image, engine))


def _build_in_child(path: str, engine_name: str | None, lang: str = "eng") -> tuple[PageModel, int]:
    import resource

    from vision.image_io import load_image
    from vision.ocr import best_engine

    os.environ.setdefault("OMP_THREAD_LIMIT", "1")
    engine = best_engine(engine_name, lang=lang)
    try:
        model = build_page_model(load_image(path), engine)
    finally:
        engine.close()
    return model, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


class _ChildFailed(Exception):
    """The OCR child crashed, ran out of time or its engine failed (not a bad page)."""


# The peak RSS (kB) of the last page-model child, for benchmarks and `doctor`.
last_child_peak_rss_kb = 0


def _build_once(
    path: str, engine_name: str | None, timeout_s: float, lang: str = "eng"
) -> PageModel:
    """Read the page in a plain child process (no multiprocessing: no resource tracker process
    beside the app, and nothing of the app's memory copied into the child)."""
    global last_child_peak_rss_kb
    import pickle
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]  # the child imports vision as this one does
    env = dict(os.environ)
    env.setdefault("OMP_THREAD_LIMIT", "1")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(root), env.get("PYTHONPATH")) if p)
    child = subprocess.Popen(
        [sys.executable, "-P", "-c", "from vision.page_model import _child_main; _child_main()"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        env=env,
        close_fds=True,
    )
    try:
        out, _ = child.communicate(pickle.dumps((path, engine_name, lang)), timeout=timeout_s)
    except subprocess.TimeoutExpired as exc:
        child.kill()  # a child past its time limit is stopped, not waited for
        child.wait()
        raise _ChildFailed(f"took longer than {timeout_s:.0f} s") from exc
    status: str = "crashed"
    value: Any = None
    if child.returncode == 0 and out:
        with contextlib.suppress(pickle.UnpicklingError, EOFError, AttributeError, ImportError):
            status, value = pickle.loads(out)
    if status == "ok":
        model, last_child_peak_rss_kb = value
        return model  # type: ignore[no-any-return]
    if status != "error":
        raise _ChildFailed("crashed")
    if isinstance(value, (VisionError, OSError)):
        raise value  # a bad page or file: the same for every engine
    raise _ChildFailed(f"failed ({value})") from value  # the engine's own failure


def _child_main() -> None:
    """The page-reading child: (path, engine, lang) pickled on stdin; ("ok", (model, peak RSS
    kB)) or ("error", exception) pickled on stdout."""
    import pickle
    import sys

    result_fd = os.dup(1)
    os.dup2(2, 1)  # whatever an OCR library prints goes to stderr, never into the result
    path, engine_name, lang = pickle.load(sys.stdin.buffer)
    try:
        result: tuple[str, object] = ("ok", _build_in_child(path, engine_name, lang))
    except Exception as exc:  # handed to the parent, which decides what it means
        result = ("error", exc)
    try:
        data = pickle.dumps(result)
    except Exception as exc:  # an exception that cannot be pickled: its message still can
        data = pickle.dumps(("error", RuntimeError(f"{type(result[1]).__name__}: {exc}")))
    with os.fdopen(result_fd, "wb") as out:
        out.write(data)


def fallback_engine(engine_name: str | None) -> str:
    """The engine to read with when ``engine_name`` failed on a page."""
    return "rapidocr" if engine_name in ("tesseract", "tesserocr", "pytesseract") else "tesseract"


def build_page_model_isolated(
    path: str | os.PathLike[str],
    engine_name: str | None = None,
    timeout_s: float = 300,
    lang: str = "eng",
) -> PageModel:
    """Build the page model in a child process so OCR's memory never weighs on the follower.

    Tesseract peaks above 250 MB on a 300 dpi page and RapidOCR higher; the follower itself
    needs a fraction of that. Errors in the child (bad image, no OCR engine, no words) come back
    as the same exception; an engine that crashes, fails or runs past ``timeout_s`` is replaced
    by the other engine, with one logged line.
    """
    try:
        return _build_once(os.fspath(path), engine_name, timeout_s, lang)
    except _ChildFailed as exc:
        other = fallback_engine(engine_name)
        log.warning(
            "OCR engine %s %s on the page; reading it with %s", engine_name or "auto", exc, other
        )
        try:
            return _build_once(os.fspath(path), other, timeout_s, lang)
        except _ChildFailed as again:
            raise PageModelError(f"reading the page failed: {other} {again}") from again


def _child_engine(engine_name: str | None, lang: str) -> OcrEngine:
    global _CHILD_ENGINE
    from vision.ocr import best_engine

    if _CHILD_ENGINE is None:
        os.environ.setdefault("OMP_THREAD_LIMIT", "1")
        _CHILD_ENGINE = best_engine(engine_name, lang=lang)
    return _CHILD_ENGINE


def _ocr_word_in_child(
    crop: np.ndarray, engine_name: str | None, lang: str = "eng"
) -> tuple[str, float]:
    from vision.ocr.base import PageSegMode

    return _child_engine(engine_name, lang).recognize_text(crop, PageSegMode.SINGLE_WORD)


def _warm_child(engine_name: str | None, lang: str) -> str:
    return _child_engine(engine_name, lang).name


_CHILD_ENGINE: OcrEngine | None = None


class WordOcrWorker:
    """Tesseract in a child process for re-reading single words from close views.

    Keeps Tesseract's memory out of the follower's process; each call has a timeout, and a word
    that cannot be read in time keeps the page's reading (an empty text with confidence 0).
    The child starts and loads its engine at once, while the page is read; until it is ready
    (seconds on a Pi) a call returns at once with the page's reading, so the finger never
    waits for the start-up.
    """

    def __init__(
        self, engine_name: str | None = None, timeout_s: float = 5.0, lang: str = "eng"
    ) -> None:
        self._pool = multiprocessing.get_context("spawn").Pool(1)
        self._engine_name = engine_name
        self._lang = lang
        self.timeout_s = timeout_s
        self._started = self._pool.apply_async(_warm_child, (engine_name, lang))

    def ready(self, wait_s: float = 0.0) -> bool:
        """Whether the child has loaded its engine (waiting up to ``wait_s`` for it)."""
        self._started.wait(wait_s)
        return self._started.ready()

    def __call__(self, crop: np.ndarray) -> tuple[str, float]:
        if not self._started.ready():
            return "", 0.0  # still starting: the page's reading stands
        result = self._pool.apply_async(_ocr_word_in_child, (crop, self._engine_name, self._lang))
        try:
            return result.get(self.timeout_s)
        except multiprocessing.TimeoutError:
            return "", 0.0

    def close(self) -> None:
        self._pool.terminate()
        self._pool.join()
