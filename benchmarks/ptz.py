"""`fingereye bench ptz`, `python -m benchmarks.ptz`: the paper's Fig. 10 and 11 (virtual PTZ).

For each page and lighting: word accuracy and run time of our pipeline, of (a) Tesseract on the
zoom-0 image alone and of (b) OpenCV's Stitcher (SCANS) on the same zoomed views then Tesseract
on the panorama. Calibration is done once and excluded from the times.
"""

from __future__ import annotations

import argparse
import collections
import os
import platform
import statistics
import time
from pathlib import Path
from types import ModuleType
from typing import Any

import cv2

from app.errors import BadInput, ExitCode
from app.output import emit_json, say
from benchmarks import wordscore
from benchmarks._data import SCANS
from drivers.ptz.virtual import VirtualPtzCamera
from vision.ocr import best_engine
from vision.ocr.base import OcrEngine, PageSegMode
from vision.ptz.calibrate import LAYOUTS, Calibration, calibrate
from vision.ptz.frames import capture_views
from vision.ptz.pipeline import read_ptz
from vision.ptz.scene import LIGHTINGS, Scene

DEFAULT_PAGES = ("phototest", "8071_093.3B", "8087_054.3B")


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("ptz", help="PTZ pipeline vs zoom-0 Tesseract vs image stitching")
    p.add_argument("--pages", nargs="+", metavar="PAGE", help="page names or image paths")
    p.add_argument(
        "--lighting",
        nargs="+",
        default=["even"],
        metavar="L",
        help=f"lighting conditions, or 'all' for the six: {', '.join(LIGHTINGS)}",
    )
    p.add_argument("--no-stitch", action="store_true", help="skip the (slow) stitching baseline")
    p.add_argument(
        "--compare-engines",
        action="store_true",
        help="also time our OCR step with pytesseract (subprocess) against tesserocr",
    )
    p.add_argument(
        "--layout",
        choices=LAYOUTS,
        default="fitted",
        help="how the 18 views are laid out over the board (grid: the first 3 x 6 version)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(handler=run)


def load_wordscore() -> ModuleType:
    """The team's word scorer (a verbatim copy in benchmarks/, so figures compare)."""
    return wordscore


def resolve_page(name: str) -> tuple[Path, Path]:
    """A page name (from the dev scans) or an image path, and its ground-truth text."""
    p = Path(name)
    image = p if p.is_file() else SCANS / f"{name}.tif"
    truth = image.with_suffix(".txt")
    if not image.exists():
        raise BadInput(f"no such page image: {image}")
    if not truth.exists():
        raise BadInput(f"page {image} has no ground truth {truth.name} beside it")
    return image, truth


def _score(ws: ModuleType, truth: str, text: str) -> dict[str, float]:
    return {
        "accuracy": round(float(ws.accuracy(truth, text)), 4),
        "recall": round(float(ws.recall(truth, text)), 4),
        "precision": round(precision(ws, truth, text), 4),
    }


def precision(ws: ModuleType, truth: str, text: str) -> float:
    """Share of the words read that are on the page (a misreading counts against it)."""
    emitted = collections.Counter(ws.words(text))
    n = sum(emitted.values())
    if not n:
        return 1.0
    return sum((collections.Counter(ws.words(truth, True)) & emitted).values()) / n


def measure_one(
    image: Path,
    truth: str,
    lighting: str,
    calib: Calibration,
    engine: OcrEngine,
    ws: ModuleType,
    stitch: bool = True,
    other_engine: OcrEngine | None = None,
) -> dict[str, Any]:
    cam = VirtualPtzCamera(Scene.for_page(image, lighting))
    zoom0, views = capture_views(cam, calib)
    out: dict[str, Any] = {"page": image.stem, "lighting": lighting}

    reading = read_ptz(zoom0, views, calib, engine)
    out["ours"] = {
        **_score(ws, truth, reading.text),
        "time_ms": round(sum(reading.timings_ms.values()), 1),
        "stages_ms": {k: round(v, 1) for k, v in reading.timings_ms.items()},
        "cuts": len(reading.cuts),
        "mean_enlargement": round(reading.mean_enlargement, 2),
    }
    if other_engine is not None:
        r2 = read_ptz(zoom0, views, calib, other_engine)
        out["ours_" + other_engine.name] = {
            **_score(ws, truth, r2.text),
            "time_ms": round(sum(r2.timings_ms.values()), 1),
            "ocr_ms": round(r2.timings_ms["ocr"], 1),
        }

    t = time.perf_counter()
    plain = engine.recognize(zoom0, PageSegMode.AUTO)
    out["zoom0_tesseract"] = {
        **_score(ws, truth, plain.text),
        "time_ms": round((time.perf_counter() - t) * 1000, 1),
    }

    if stitch:
        t = time.perf_counter()
        stitcher = cv2.Stitcher_create(cv2.Stitcher_SCANS)  # type: ignore[attr-defined]
        try:
            status, pano = stitcher.stitch(views)
        except cv2.error:
            # Views of bare table give the matcher nothing; OpenCV asserts instead of failing.
            status, pano = -1, None
        stitch_ms = (time.perf_counter() - t) * 1000
        entry: dict[str, Any] = {"status": int(status), "stitch_ms": round(stitch_ms, 1)}
        if status == cv2.Stitcher_OK and pano is not None:
            t = time.perf_counter()
            text = engine.recognize(pano, PageSegMode.AUTO).text
            ocr_ms = (time.perf_counter() - t) * 1000
            entry.update(_score(ws, truth, text))
            entry["ocr_ms"] = round(ocr_ms, 1)
            entry["panorama_px"] = [int(pano.shape[1]), int(pano.shape[0])]
        else:
            entry.update({"accuracy": 0.0, "recall": 0.0, "ocr_ms": 0.0})
        entry["time_ms"] = round(stitch_ms + entry["ocr_ms"], 1)
        out["stitching"] = entry
    return out


def _mean(values: list[float]) -> float:
    return round(statistics.fmean(values), 4) if values else 0.0


def _means(runs: list[dict[str, Any]], method: str) -> dict[str, Any]:
    out: dict[str, Any] = {
        "accuracy": _mean([r[method]["accuracy"] for r in runs]),
        "recall": _mean([r[method]["recall"] for r in runs]),
        "time_ms": round(_mean([r[method]["time_ms"] for r in runs]), 1),
    }
    if all("precision" in r[method] for r in runs):
        out["precision"] = _mean([r[method]["precision"] for r in runs])
    return out


def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
    methods = [m for m in ("ours", "zoom0_tesseract", "stitching") if runs and m in runs[0]]
    per_page: dict[str, Any] = {}
    for page in dict.fromkeys(r["page"] for r in runs):
        rs = [r for r in runs if r["page"] == page]
        entry: dict[str, Any] = {m: _means(rs, m) for m in methods}
        if "stitching" in entry and entry["ours"]["time_ms"]:
            entry["stitch_time_over_ours"] = round(
                entry["stitching"]["time_ms"] / entry["ours"]["time_ms"], 2
            )
            entry["ours_not_below_stitching"] = (
                entry["ours"]["accuracy"] >= entry["stitching"]["accuracy"]
            )
        per_page[page] = entry
    overall: dict[str, Any] = {m: _means(runs, m) for m in methods}
    if "stitching" in overall and overall["ours"]["time_ms"]:
        overall["stitch_time_over_ours"] = round(
            overall["stitching"]["time_ms"] / overall["ours"]["time_ms"], 2
        )
        # A stitch that fails ends early and makes the stitcher look fast: the same ratio
        # over the runs where it produced a panorama.
        ok = [r for r in runs if r["stitching"].get("status", 0) == 0]
        overall["stitched_runs"] = len(ok)
        ours_ok = _mean([r["ours"]["time_ms"] for r in ok])
        if ours_ok:
            overall["stitch_time_over_ours_when_stitched"] = round(
                _mean([r["stitching"]["time_ms"] for r in ok]) / ours_ok, 2
            )
    return {"per_page": per_page, "overall": overall}


def bench(
    pages: list[str] | None = None,
    lightings: list[str] | None = None,
    stitch: bool = True,
    compare_engines: bool = False,
    layout: str = "fitted",
) -> dict[str, Any]:
    """The whole benchmark as one dictionary (what `python -m benchmarks.ptz` prints)."""
    os.environ.setdefault("OMP_THREAD_LIMIT", "1")
    ws = load_wordscore()
    names = list(pages or DEFAULT_PAGES)
    lights = list(lightings or ["even"])
    if "all" in lights:
        lights = list(LIGHTINGS)
    for light in lights:
        if light not in LIGHTINGS:
            raise BadInput(f"unknown lighting {light!r}; choose from {', '.join(LIGHTINGS)}")
    resolved = [resolve_page(n) for n in names]
    scene = Scene()
    calib, _frames = calibrate(VirtualPtzCamera(scene), scene.home_pose(), layout=layout)
    engine = best_engine()
    other = None
    if compare_engines:
        other = best_engine("pytesseract" if engine.name == "tesserocr" else "tesserocr")
    runs = []
    try:
        for image, truth_path in resolved:
            truth = ws.read_truth(truth_path)
            for light in lights:
                runs.append(measure_one(image, truth, light, calib, engine, ws, stitch, other))
    finally:
        engine.close()
        if other is not None:
            other.close()
    return {
        "machine": {
            "machine": platform.machine(),
            "cores": os.cpu_count(),
            "load_1min": round(os.getloadavg()[0], 2),
            "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        },
        "engine": engine.name,
        "calibration_s": round(calib.duration_s, 2),
        "layout": calib.layout,
        "view_zooms": [round(v.zoom, 2) for v in calib.views],
        "lightings": lights,
        "runs": runs,
        **summarise(runs),
    }


def run(args: argparse.Namespace) -> ExitCode:
    doc = bench(args.pages, args.lighting, not args.no_stitch, args.compare_engines, args.layout)
    if args.json:
        emit_json(doc)
        return ExitCode.OK
    say(
        f"PTZ benchmark ({doc['engine']}, {doc['layout']} layout), "
        f"calibration {doc['calibration_s']} s (not counted)"
    )
    for r in doc["runs"]:
        parts = [f"{r['page']:>12} {r['lighting']:>9}"]
        for m in ("ours", "zoom0_tesseract", "stitching"):
            if m in r:
                parts.append(f"{m} {100 * r[m]['accuracy']:5.1f}% {r[m]['time_ms']:7.0f} ms")
        say("  ".join(parts))
    for page, entry in doc["per_page"].items():
        line = f"mean {page}: " + ", ".join(
            f"{m} {100 * entry[m]['accuracy']:.1f}%"
            for m in ("ours", "zoom0_tesseract", "stitching")
            if m in entry
        )
        if "stitch_time_over_ours" in entry:
            line += f", stitching/ours time {entry['stitch_time_over_ours']}x"
        say(line)
    return ExitCode.OK


def main(argv: list[str] | None = None) -> dict[str, object]:
    """``python -m benchmarks.ptz [--lighting all] [--pages ...] [--layout fitted|grid]``."""
    p = argparse.ArgumentParser(prog="python -m benchmarks.ptz")
    p.add_argument("--pages", nargs="+")
    p.add_argument("--lighting", nargs="+", default=["even"])
    p.add_argument("--no-stitch", action="store_true")
    p.add_argument("--compare-engines", action="store_true")
    p.add_argument("--layout", choices=LAYOUTS, default="fitted")
    args = p.parse_args(argv or [])
    return bench(args.pages, args.lighting, not args.no_stitch, args.compare_engines, args.layout)


if __name__ == "__main__":
    import json
    import sys

    print(json.dumps(main(sys.argv[1:]), indent=2))
