"""Tesseract, RapidOCR and `auto` on every page with a truth: recall, in-order accuracy,
precision (share of emitted words that are on the page), time, and the OCR child's peak RSS.

usage: python -m benchmarks.ocr_engines [--engines auto tesseract rapidocr] [--only LABEL ...]
[--lang LANG] [--no-cli] (prints one JSON document). Each input is read in the language its
reader would set (the French worksheets in `fra`, the rest in `eng`) unless --lang says one.
Each engine reads every input in its own child process, as the page
model does, so the child's peak RSS is the engine's. The scans are read at full resolution and
scaled to 640 px wide (what the fingertip camera sees of a whole page); the photos as taken,
and the receipt also at 640 px wide. About 6-10 minutes on 2 cores.
"""

from __future__ import annotations

import argparse
import collections
import json
import multiprocessing
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OWN = ROOT / "tests" / "data" / "ocr"
SHARED = next(
    (
        p
        for p in (ROOT.parent / "shared" / "data" / "ocr", Path("/work/shared/data/ocr"))
        if p.is_dir()
    ),
    ROOT.parent / "shared" / "data" / "ocr",
)
TRUTH_DIRS = (ROOT / "benchmarks" / "data", OWN / "truth")
CAMERA_WIDTH_PX = 640


def _find(rel: str) -> Path | None:
    for base in (OWN, SHARED):
        if (base / rel).exists():
            return base / rel
    return None


def truth_for(image: Path) -> str | None:
    for candidate in (image.with_suffix(".txt"), *(d / (image.stem + ".txt") for d in TRUTH_DIRS)):
        if candidate.exists():
            return candidate.read_text(encoding="utf-8")
    return None


def lang_for(label: str) -> str:
    """The language a reader of this input sets in their profile (Tesseract's name)."""
    return "fra" if "French" in label else "eng"


def inputs() -> list[tuple[str, Path, int | None]]:
    """(label, image, width to scale to or None) for every page with a truth."""
    out: list[tuple[str, Path, int | None]] = []
    for name in ("phototest.tif", "8071_093.3B.tif", "8087_054.3B.tif"):
        path = _find(f"scans/{name}")
        if path is not None:
            out.append((f"scan {path.stem}", path, None))
            out.append((f"scan {path.stem} @640", path, CAMERA_WIDTH_PX))
    for name in ("docunet_4_2.png", "docunet_1_1.png"):
        path = _find(f"photos/{name}")
        if path is not None:
            out.append((f"photo {path.stem}", path, None))
    receipt = _find("photos/docunet_4_2.png")
    if receipt is not None:
        out.append(("photo docunet_4_2 @640", receipt, CAMERA_WIDTH_PX))
    for path in (
        sorted((SHARED / "photos-fr").glob("*.jpg")) if (SHARED / "photos-fr").is_dir() else []
    ):
        out.append((f"photo {path.stem[-6:]} (French)", path, None))
    return [(label, p, w) for label, p, w in out if truth_for(p) is not None]


def precision(truth: str, got: str, ws) -> float:  # type: ignore[no-untyped-def]
    emitted = collections.Counter(ws.words(got))
    n = sum(emitted.values())
    if not n:
        return 1.0
    return sum((collections.Counter(ws.words(truth, True)) & emitted).values()) / n


def _read_one(
    engine_name: str, path: str, width: int | None, lang: str = "eng"
) -> dict[str, object]:
    """In a fresh child: load the engine, read one input; figures and the child's peak RSS."""
    import cv2

    from benchmarks import wordscore as ws
    from vision.image_io import load_image
    from vision.memory import peak_rss_mb
    from vision.ocr import best_engine
    from vision.read_page import read_page

    t0 = time.perf_counter()
    engine = best_engine(engine_name, lang)
    load_s = time.perf_counter() - t0
    image = load_image(path)
    if width is not None:
        h = round(image.shape[0] * width / image.shape[1])
        image = cv2.resize(image, (width, h), interpolation=cv2.INTER_AREA)
    t1 = time.perf_counter()
    c1 = time.process_time()
    reading = read_page(image, engine)
    seconds = time.perf_counter() - t1
    cpu_seconds = time.process_time() - c1  # what load does not change
    engine.close()
    truth = truth_for(Path(path)) or ""
    return {
        "recall": round(ws.recall(truth, reading.text), 4),
        "in_order": round(ws.accuracy(truth, reading.text), 4),
        "precision": round(precision(truth, reading.text, ws), 4),
        "words_read": len(reading.words),
        "truth_words": len(ws.words(truth, True)),
        "path": reading.path,
        "engine": getattr(engine, "parts", engine.name),
        "seconds": round(seconds, 2),
        "cpu_seconds": round(cpu_seconds, 2),
        "load_seconds": round(load_s, 2),
        # ru_maxrss would be the spawning parent's peak if that were larger (it carries over exec)
        "child_peak_rss_mb": round(
            peak_rss_mb() or resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1
        ),
        "size": [image.shape[1], image.shape[0]],
        "lang": lang,
    }


def _timed_cli(image: Path, engine: str) -> dict[str, object]:
    """`fingereye read IMAGE --json` as a user runs it: wall time and peak RSS."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        [sys.executable, "-m", "app", "read", str(image), "--json", "--engine", engine],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={**os.environ, "OMP_THREAD_LIMIT": "1"},
    )
    out, err = proc.communicate()
    wall = time.perf_counter() - t0
    doc = json.loads(out) if proc.returncode == 0 else {}
    return {
        "exit": proc.returncode,
        "wall_seconds": round(wall, 2),
        "read_seconds": round(float(doc.get("total_ms", 0)) / 1000, 2),
        "stderr": err.decode(errors="replace").strip()[-200:],
    }


def _summary(pages: dict[str, dict[str, float]]) -> dict[str, object]:
    def mean(keys: list[str], field: str) -> float | None:
        vals = [pages[k][field] for k in keys if k in pages]
        return round(sum(vals) / len(vals), 4) if vals else None

    full = [k for k in pages if k.startswith("scan") and "@640" not in k]
    small = [k for k in pages if k.startswith("scan") and "@640" in k]
    return {
        "scans_full_recall": mean(full, "recall"),
        "scans_full_in_order": mean(full, "in_order"),
        "scans_640_recall": mean(small, "recall"),
        "scans_640_in_order": mean(small, "in_order"),
        "lowest_precision": min(p["precision"] for p in pages.values()),
    }


def main(argv: list[str] | None = None) -> dict[str, object]:
    p = argparse.ArgumentParser(prog="python -m benchmarks.ocr_engines")
    p.add_argument("--engines", nargs="+", default=["auto", "tesseract", "rapidocr"])
    p.add_argument(
        "--only", nargs="+", metavar="LABEL", help="inputs whose label holds one of these"
    )
    p.add_argument(
        "--lang", help="read every input in this language (default: French pages in fra)"
    )
    p.add_argument("--no-cli", action="store_true", help="skip the timed `fingereye read` runs")
    args = p.parse_args(argv or [])
    items = [
        (label, str(path), width)
        for label, path, width in inputs()
        if not args.only or any(o in label for o in args.only)
    ]
    ctx = multiprocessing.get_context("spawn")
    results: dict[str, object] = {"loadavg_before": Path("/proc/loadavg").read_text().strip()}
    for name in args.engines:
        pages: dict[str, dict[str, object]] = {}
        for label, path, width in items:
            with ctx.Pool(1) as pool:  # one child per page: its peak RSS is that page's
                pages[label] = pool.apply(
                    _read_one, (name, path, width, args.lang or lang_for(label))
                )
        results[name] = {
            "summary": _summary(pages),  # type: ignore[arg-type]
            "max_child_peak_rss_mb": max(float(p["child_peak_rss_mb"]) for p in pages.values()),  # type: ignore[arg-type]
            "pages": pages,
        }
    if not args.no_cli:
        timed: dict[str, object] = {}
        phototest = _find("scans/phototest.tif")
        unlv = _find("scans/8087_054.3B.tif")
        for label, image in (("640px page (phototest)", phototest), ("UNLV page", unlv)):
            if image is not None:
                timed[label] = {e: _timed_cli(image, e) for e in args.engines}
        results["fingereye_read"] = timed
    results["loadavg_after"] = Path("/proc/loadavg").read_text().strip()
    return results


if __name__ == "__main__":
    os.environ.setdefault("OMP_THREAD_LIMIT", "1")
    print(json.dumps(main(sys.argv[1:]), indent=2))
