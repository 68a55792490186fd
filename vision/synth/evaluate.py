"""Scoring a follower against a simulated reading: words hit in order, false words, pose error,
latency and time per frame, with Tesseract-on-every-frame as the baseline in the same run."""

from __future__ import annotations

import resource
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import cv2
import numpy as np

from vision.follow import WORD, Follower, FollowEvent, FollowSettings, WordReader
from vision.page_model import PageModel
from vision.synth.camera import SimulatedFingertip
from vision.synth.render import RenderSettings
from vision.synth.trajectory import TrajectorySettings


@dataclass
class FollowRun:
    events: list[FollowEvent]
    frame_ms: list[float]
    localisation_error_px: list[float]
    word_sequence: list[int]
    entry_s: dict[int, float]
    frame_count: int
    dropped: dict[str, int] = field(default_factory=dict)
    close_view_reads: int = 0

    @property
    def emitted(self) -> list[FollowEvent]:
        return [e for e in self.events if e.kind == WORD]


def in_order_matches(truth: list[int], emitted: list[int]) -> list[tuple[int, int]]:
    """Longest common subsequence of two word-id sequences: (truth index, emitted index) pairs."""
    n, m = len(truth), len(emitted)
    # Word ids are unique on the page and both sequences mostly ascend, so a band around the
    # diagonal is not enough (a run may drop whole lines); plain DP on small int arrays is fine.
    table = np.zeros((n + 1, m + 1), dtype=np.int32)
    e = np.array(emitted, dtype=np.int64)
    for i in range(1, n + 1):
        same = e == truth[i - 1]
        prev = table[i - 1]
        row = np.maximum(prev[1:], np.where(same, prev[:-1] + 1, 0))
        # running max along the row gives max(table[i][j-1], ...)
        table[i, 1:] = np.maximum.accumulate(row)
    pairs = []
    i, j = n, m
    while i > 0 and j > 0:
        if truth[i - 1] == emitted[j - 1] and table[i, j] == table[i - 1, j - 1] + 1:
            pairs.append((i - 1, j - 1))
            i, j = i - 1, j - 1
        elif table[i - 1, j] >= table[i, j - 1]:
            i -= 1
        else:
            j -= 1
    pairs.reverse()
    return pairs


def run_simulated(
    page: np.ndarray,
    model: PageModel,
    trajectory: TrajectorySettings,
    render: RenderSettings,
    word_reader: WordReader | None = None,
    fps: float = 30.0,
    on_frame: Callable[[int, np.ndarray], None] | None = None,
) -> FollowRun:
    """Read a page with the simulated fingertip camera and a follower; collect the raw figures."""
    sim = SimulatedFingertip(page, model, trajectory, render, fps)
    follower = Follower(
        model, FollowSettings(reading_point_frac=render.reading_point_frac), word_reader
    )
    rp = sim.reading_point_px
    events: list[FollowEvent] = []
    frame_ms: list[float] = []
    errors: list[float] = []
    for frame in sim:
        if on_frame is not None:
            on_frame(frame.index, frame.image)
        t0 = time.perf_counter()
        got = follower.process(frame.image, frame.t_s, frame.index)
        frame_ms.append((time.perf_counter() - t0) * 1000)
        events.extend(got)
        loc = follower.frame_location
        if loc is not None:
            x, y = loc.to_page(*rp)
            errors.append(float(np.hypot(x - frame.pose.x, y - frame.pose.y)))
    return FollowRun(
        events,
        frame_ms,
        errors,
        sim.word_sequence,
        sim.trajectory.word_entry_s,
        sim.frame_count,
        dict(follower.stats.dropped),
        follower.stats.close_view_reads,
    )


def score(run: FollowRun) -> dict[str, object]:
    """The figures of one run (fractions 0-1, milliseconds, page pixels)."""
    emitted = run.emitted
    pairs = in_order_matches(
        run.word_sequence, [e.word_id if e.word_id is not None else -1 for e in emitted]
    )
    hits = len(pairs)
    ms_of_frame = dict(enumerate(run.frame_ms))
    latencies = []
    for _ti, ej in pairs:
        ev = emitted[ej]
        assert ev.word_id is not None
        lag_s = max(0.0, ev.t_s - run.entry_s[ev.word_id])
        latencies.append(lag_s * 1000 + ms_of_frame.get(ev.frame_index, 0.0))
    times = np.array(run.frame_ms) if run.frame_ms else np.zeros(1)
    err = np.array(run.localisation_error_px) if run.localisation_error_px else np.array([np.nan])
    return {
        "frames": run.frame_count,
        "words_truth": len(run.word_sequence),
        "words_emitted": len(emitted),
        "hit_rate": hits / max(len(run.word_sequence), 1),
        "false_word_rate": (len(emitted) - hits) / max(len(emitted), 1),
        "median_ms": float(np.median(times)),
        "p95_ms": float(np.percentile(times, 95)),
        "localisation_error_px": float(np.median(err)),
        "localisation_error_p95_px": float(np.percentile(err, 95)),
        "located_fraction": len(run.localisation_error_px) / max(run.frame_count, 1),
        "latency_ms": float(np.median(latencies)) if latencies else float("nan"),
        "events": {
            k: sum(1 for e in run.events if e.kind == k)
            for k in sorted({e.kind for e in run.events})
        },
        "dropped": run.dropped,
        "close_view_reads": run.close_view_reads,
    }


def peak_rss_mb() -> float:
    """Peak resident memory of this process so far (Linux reports kB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def tesseract_baseline_ms(
    page: np.ndarray,
    model: PageModel,
    trajectory: TrajectorySettings,
    render: RenderSettings,
    frames: int,
    fps: float = 30.0,
) -> dict[str, list[float]]:
    """Tesseract on every frame, in ms, on frames spread over the same simulated reading.

    "read": each frame prepared as the project's page reader prepares a page (small print
    enlarged to 18 px, adaptive threshold, specks removed) and read as one block of text, so
    Tesseract reads every frame. "auto": the same with Tesseract's page layout analysis, which on
    rotated, shadowed close views usually finds no text and gives up within a few ms (no words).
    Also the quality gate's time on the same frames ("gate").
    """
    from vision.image_io import to_gray
    from vision.ocr import best_engine
    from vision.ocr.base import PageSegMode
    from vision.preprocess import binarize, clean_binary, estimate_text_height
    from vision.quality import QualityGate
    from vision.read_page import MAX_UPSCALE, MIN_TEXT_HEIGHT_PX

    sim = SimulatedFingertip(page, model, trajectory, render, fps)
    engine = best_engine()
    gate = QualityGate()
    times: dict[str, list[float]] = {"read": [], "auto": [], "gate": []}
    try:
        for i in np.linspace(0, sim.frame_count - 1, max(1, frames)).astype(int):
            image = sim.frame(int(i)).image
            t0 = time.perf_counter()
            gate.judge(image)
            times["gate"].append((time.perf_counter() - t0) * 1000)
            for mode, psm in (("read", PageSegMode.SINGLE_BLOCK), ("auto", PageSegMode.AUTO)):
                t0 = time.perf_counter()
                gray = to_gray(image)
                ink = clean_binary(binarize(gray))
                text_h = estimate_text_height(ink)
                if text_h < MIN_TEXT_HEIGHT_PX:
                    k = min(MAX_UPSCALE, MIN_TEXT_HEIGHT_PX / max(text_h, 1.0))
                    big = cv2.resize(gray, None, fx=k, fy=k, interpolation=cv2.INTER_CUBIC)
                    ink = clean_binary(binarize(big))
                engine.recognize(255 - ink, psm)
                times[mode].append((time.perf_counter() - t0) * 1000)
    finally:
        engine.close()
    return times


def bench_follow(
    page_path: str,
    reading_speed_wpm: float = 120.0,
    frame_size: tuple[int, int] = (320, 240),
    max_lines: int = 0,
    baseline_frames: int = 30,
    close_ocr: bool = True,
    seed: int = 1,
) -> dict[str, object]:
    """The follow benchmark on one page image: the follower, then per-frame Tesseract.

    The page is read in a child process (as `fingereye follow` does), so ``peak_rss_mb`` is the
    follower's process: page model, simulated camera and follower. The unsure-word OCR worker is
    a separate process and is not counted. The baseline runs after the peak is taken.
    """
    from vision.errors import BadImage
    from vision.page_model import WordOcrWorker, build_page_model_isolated

    # grey straight from the file: a 300 dpi colour page would add 25 MB to the peak
    page = cv2.imread(page_path, cv2.IMREAD_GRAYSCALE)
    if page is None or page.size == 0:
        raise BadImage(f"{page_path} is not an image OpenCV reads")
    t0 = time.perf_counter()
    model = build_page_model_isolated(page_path)
    model_s = time.perf_counter() - t0
    trajectory = TrajectorySettings(
        reading_speed_wpm=reading_speed_wpm, max_lines=max_lines, seed=seed
    )
    render = RenderSettings(frame_size=frame_size, seed=seed + 1)
    reader = WordOcrWorker() if close_ocr else None
    if reader is not None:
        reader.ready(120.0)  # measured with the close view's reader loaded, as while reading
    try:
        run = run_simulated(page, model, trajectory, render, reader)
    finally:
        if reader is not None:
            reader.close()
    figures: dict[str, object] = dict(score(run))
    figures["peak_rss_mb"] = peak_rss_mb()
    baseline = tesseract_baseline_ms(page, model, trajectory, render, baseline_frames)
    base_median = float(np.median(baseline["read"]))
    ours = max(float(figures["median_ms"]), 1e-6)  # type: ignore[arg-type]
    figures["baseline_median_ms"] = base_median
    figures["baseline_frames"] = len(baseline["read"])
    figures["speedup"] = base_median / ours
    figures["baseline_auto_median_ms"] = float(np.median(baseline["auto"]))
    figures["speedup_vs_auto"] = figures["baseline_auto_median_ms"] / ours  # type: ignore[operator]
    figures["gate_median_ms"] = float(np.median(baseline["gate"]))
    figures["gate_max_ms"] = float(np.max(baseline["gate"]))
    figures.update(
        page=page_path,
        reading_speed_wpm=reading_speed_wpm,
        frame_size=f"{frame_size[0]}x{frame_size[1]}",
        page_model_s=round(model_s, 2),
        page_words=len(model.words),
        page_lines=len(model.lines),
        truth="the page model's own words in reading order (the simulated reader reads those)",
    )
    return figures
