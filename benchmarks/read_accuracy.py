"""`fingereye read` word scores on the shared scans and photos, beside plain Tesseract.

Run: `python -m benchmarks.read_accuracy` (prints one JSON document).
"""

from __future__ import annotations

import json
import os
import subprocess
import time
from pathlib import Path

from benchmarks import wordscore
from benchmarks._data import OWN_TRUTH, PHOTOS, SCANS


def _wordscore():  # type: ignore[no-untyped-def]
    return wordscore


def _truth_for(image: Path) -> str | None:
    for candidate in (image.with_suffix(".txt"), OWN_TRUTH / (image.stem + ".txt")):
        if candidate.exists():
            return candidate.read_text(encoding="utf-8")
    return None


def _plain_tesseract(image: Path) -> tuple[str, float]:
    t0 = time.perf_counter()
    out = subprocess.run(
        ["tesseract", str(image), "-"],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "OMP_THREAD_LIMIT": "1"},
    ).stdout
    return out, time.perf_counter() - t0


def main() -> dict[str, object]:
    from vision.image_io import load_image
    from vision.ocr import best_engine
    from vision.read_page import read_page

    ws = _wordscore()
    engine = best_engine()
    pages: dict[str, object] = {}
    images = sorted(SCANS.glob("*.tif")) + sorted(PHOTOS.glob("*.png"))
    for image in images:
        t0 = time.perf_counter()
        reading = read_page(load_image(image), engine)
        ours_s = time.perf_counter() - t0
        plain, plain_s = _plain_tesseract(image)
        entry: dict[str, object] = {
            "words_read": len(reading.words),
            "straightened": reading.straightened,
            "seconds": round(ours_s, 2),
            "plain_tesseract_seconds": round(plain_s, 2),
        }
        truth = _truth_for(image)
        if truth is not None:
            entry.update(
                recall=round(ws.recall(truth, reading.text), 4),
                accuracy=round(ws.accuracy(truth, reading.text), 4),
                plain_tesseract_recall=round(ws.recall(truth, plain), 4),
                plain_tesseract_accuracy=round(ws.accuracy(truth, plain), 4),
                truth_words=len(ws.words(truth, True)),
            )
        pages[image.name] = entry
    engine.close()
    return {"engine": engine.name, "pages": pages}


if __name__ == "__main__":
    os.environ.setdefault("OMP_THREAD_LIMIT", "1")
    print(json.dumps(main(), indent=2))
