"""Every language end to end: a page read (OCR), its lines in braille, its first line spoken.

Pages: each language's known text (tests/data/ocr/languages/) printed through a print-like
path (vision/synth/text_page.py) clean and degraded, and the two real French photos
(tests/data/ocr/photos-fr/). Recall and in-order accuracy with Unicode folding
(benchmarks/_wordscore_unicode.py); beside it the English model on the same page, to show what
choosing the language buys; the page's language as detected; per-word braille slices against
the in-context braille; the first line rendered by the language's espeak-ng voice.

Run: `python -m benchmarks.languages [--quick]` (prints one JSON document).
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path
from typing import Any

from benchmarks import _wordscore_unicode as ws
from benchmarks._data import DATA

PAGES = DATA / "ocr" / "languages"
PHOTOS_FR = DATA / "ocr" / "photos-fr"
# The French worksheet's shipped transcription has one typo: the photo prints "déroulaient"
# (looked at, 2026-12-18). Scored both ways; the data file stays as its source gave it.
ERRATA = {"déroulaients": "déroulaient"}


def first_sentence(text: str) -> str:
    """The page's first line as spoken: up to the first full stop (or Devanagari danda)."""
    return text.replace("।", ".").split(".")[0]


def _read(image: Any, lang: str) -> tuple[str, float]:
    from vision.ocr import best_engine
    from vision.read_page import read_page

    engine = best_engine(lang=lang)
    try:
        t0 = time.perf_counter()
        text = read_page(image, engine).text
        return text, time.perf_counter() - t0
    finally:
        engine.close()


def _scores(truth: str, got: str) -> dict[str, float]:
    return {
        "recall": round(ws.recall(truth, got), 4),
        "accuracy": round(ws.accuracy(truth, got), 4),
        "recall_without_accents": round(ws.recall(truth, got, accents=False), 4),
    }


def _braille(code: str, text: str) -> dict[str, object]:
    from app.braille import BrailleTranslator

    translator = BrailleTranslator(2, language=code)
    lines = [line for line in text.splitlines() if line.strip()]
    words = gaps = 0
    for line in lines:
        result = translator.translate(line)
        words += len(result.words)
        sliced = tuple(c for w in result.words for c in w.cells)
        gaps += sliced != tuple(c for c in result.cells if c)
        gaps += sum(1 for w in result.words if not w.cells)
    return {"table": translator.table, "words": words, "lines_with_slicing_gaps": gaps}


def _speech(voice: str, line: str) -> dict[str, object]:
    from drivers.speech.synth import Pyttsx3Synth

    synth = Pyttsx3Synth(rate_wpm=175, voice=voice)
    try:
        t0 = time.perf_counter()
        clip = synth.render(line)
        render_s = time.perf_counter() - t0
    finally:
        synth.close()
    n_words = len(line.split())
    return {
        "voice": voice,
        "words": n_words,
        "audio_s": round(clip.duration_s, 2),
        "s_per_word": round(clip.duration_s / max(n_words, 1), 3),
        "render_s": round(render_s, 2),
    }


def main(quick: bool = False) -> dict[str, object]:
    from app.languages import detect_page_language
    from profiles.languages import LANGUAGES
    from vision.image_io import load_image
    from vision.synth.text_page import PrintSettings, print_page

    degraded = PrintSettings(font_px=26, blur_sigma=1.6, noise_sigma=14.0, jpeg_quality=50)
    results: dict[str, object] = {}
    detected_right = 0
    for code, row in LANGUAGES.items():
        truth = (PAGES / f"{code}.txt").read_text(encoding="utf-8")
        clean = print_page(truth, row.script)
        got, secs = _read(clean, row.tesseract)
        entry: dict[str, object] = {
            "truth_words": len(truth.split()),
            "clean": {**_scores(truth, got), "seconds": round(secs, 2)},
        }
        if not quick:
            got_d, _ = _read(print_page(truth, row.script, degraded), row.tesseract)
            entry["degraded"] = _scores(truth, got_d)
            if row.tesseract != "eng":
                got_e, _ = _read(clean, "eng")
                entry["clean_with_english_model"] = _scores(truth, got_e)
            t0 = time.perf_counter()
            guess = detect_page_language(clean).code
            entry["detected"] = {"language": guess, "seconds": round(time.perf_counter() - t0, 2)}
            detected_right += guess == code
        entry["braille"] = _braille(code, got)
        entry["speech"] = _speech(row.voice, first_sentence(truth))
        results[code] = entry
    photos: dict[str, object] = {}
    for image in sorted(PHOTOS_FR.glob("*.jpg")):
        truth = image.with_suffix(".txt").read_text(encoding="utf-8")
        page = load_image(image)
        got, secs = _read(page, "fra")
        got_e, _ = _read(page, "eng")
        corrected = truth
        for wrong, right in ERRATA.items():
            corrected = corrected.replace(wrong, right)
        photos[image.stem] = {
            "truth_words": len(truth.split()),
            "fra": {**_scores(truth, got), "seconds": round(secs, 2)},
            "fra_truth_typo_corrected": _scores(corrected, got),
            "eng": _scores(truth, got_e),
        }
        if not quick:
            photos[image.stem]["detected"] = detect_page_language(page).code  # type: ignore[index]
    loadavg = Path("/proc/loadavg")
    load = loadavg.read_text().split()[:3] if loadavg.exists() else []
    return {
        "languages": results,
        "photos_fr": photos,
        "detection_correct": None if quick else f"{detected_right}/{len(LANGUAGES)}",
        "started_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime()),
        "loadavg": load,
    }


if __name__ == "__main__":
    os.environ.setdefault("OMP_THREAD_LIMIT", "1")
    print(json.dumps(main("--quick" in sys.argv[1:]), ensure_ascii=False, indent=1))
