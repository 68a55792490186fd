"""`fingereye bench follow --page IMAGE`: the follower on a simulated reading of a real page.

Per-frame time (median, p95), words hit in order, false words, localisation error (page px),
frame-to-word latency and peak memory, with Tesseract on every frame as the baseline in the same
run. Measure with one core: OMP_THREAD_LIMIT=1 (set by the CLI) and, for frame times, `taskset`.
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

from app.commands.follow import parse_frame_size
from app.errors import BadInput, ExitCode
from app.output import emit_json, say
from vision.synth.evaluate import bench_follow


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("follow", help="follow a simulated fingertip reading of a page image")
    p.add_argument("--page", required=True, metavar="IMAGE", help="page image (scan or photo)")
    p.add_argument("--wpm", type=float, default=120.0, help="reading speed (default 120)")
    p.add_argument("--frame-size", default="320x240", help="fingertip frame size, WxH")
    p.add_argument("--max-lines", type=int, default=0, help="read only the first N lines")
    p.add_argument("--baseline-frames", type=int, default=30, help="frames OCR'd for the baseline")
    p.add_argument("--no-close-ocr", action="store_true", help="never re-read unsure words")
    p.add_argument("--seed", type=int, default=1, help="seed of the simulated hand")
    p.add_argument("--cpu", type=int, help="pin to this core (default: the first allowed one)")
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> ExitCode:
    if not 20 <= args.wpm <= 400:
        raise BadInput(f"reading speed {args.wpm:g} wpm is outside 20-400")
    if not Path(args.page).is_file():
        raise BadInput(f"no such image: {args.page}")
    if args.baseline_frames < 1 or args.max_lines < 0:
        raise BadInput("--baseline-frames must be at least 1 and --max-lines not negative")
    cpu = _pin(args.cpu)
    figures = bench_follow(
        args.page,
        args.wpm,
        parse_frame_size(args.frame_size),
        args.max_lines,
        args.baseline_frames,
        close_ocr=not args.no_close_ocr,
        seed=args.seed,
    )
    figures["pinned_cpu"] = cpu
    figures = {k: _round(v) for k, v in figures.items()}
    if args.json:
        emit_json(figures)
        return ExitCode.OK
    say(f"page {args.page}: {figures['words_truth']} words at {args.wpm:g} wpm")
    say(f"hit rate {figures['hit_rate']:.1%}, false words {figures['false_word_rate']:.1%}")
    say(f"frame time median {figures['median_ms']} ms, p95 {figures['p95_ms']} ms")
    say(f"Tesseract per frame {figures['baseline_median_ms']} ms: {figures['speedup']}x faster")
    say(f"localisation error {figures['localisation_error_px']} px")
    say(f"frame to word latency {figures['latency_ms']} ms")
    say(f"peak memory {figures['peak_rss_mb']} MB")
    return ExitCode.OK


def _pin(cpu: int | None) -> int | None:
    """Run on one core, as the targets are stated (children inherit it)."""
    if not hasattr(os, "sched_setaffinity"):
        return None
    allowed = sorted(os.sched_getaffinity(0))
    chosen = allowed[0] if cpu is None else cpu
    if chosen not in allowed:
        raise BadInput(f"core {chosen} is not available (allowed: {allowed})")
    os.sched_setaffinity(0, {chosen})
    return chosen


def _round(value: object) -> object:
    if isinstance(value, float):
        return round(value, 4) if math.isfinite(value) else None
    return value
