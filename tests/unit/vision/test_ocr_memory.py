"""RapidOCR's memory: pages detected in strips (every line read once), and the OCR child's
peak RSS on a tall photo within its bound."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from vision.image_io import load_image
from vision.ocr import rapidocr_engine
from vision.ocr.rapidocr_engine import DET_MIN_SIDE_PX, RapidOcrEngine, detection_strips

ROOT = Path(__file__).resolve().parents[3]
OWN = ROOT / "tests" / "data" / "ocr"
RECEIPT = OWN / "photos" / "docunet_4_2.png"
RECEIPT_TRUTH = OWN / "truth" / "docunet_4_2.txt"
# Measured 2026-12-18 (docs/ocr.md): RapidOCR alone on the receipt in a fresh child 354 MB
# (609-619 MB before strips and one-line recognition); the bound is 1.3 times that.
RECEIPT_CHILD_BOUND_MB = 460


@pytest.fixture(scope="module")
def rapid() -> Iterator[RapidOcrEngine]:
    if not RapidOcrEngine.check():
        pytest.skip("rapidocr / onnxruntime or its bundled models are not installed")
    engine = RapidOcrEngine()
    yield engine
    engine.close()


@pytest.mark.parametrize(
    "height,width", [(1609, 796), (1294, 640), (2000, 990), (2000, 600), (1500, 2000)]
)
def test_strip_cores_cover_every_row_once_and_keep_the_detectors_scale(
    height: int, width: int
) -> None:
    strips = detection_strips(height, width)
    assert len(strips) >= 2
    rows = [r for _top, _bottom, core0, core1 in strips for r in range(core0, core1)]
    assert rows == list(range(height))
    for top, bottom, core0, core1 in strips:
        assert top <= core0 < core1 <= bottom
        # as tall as the page's short side or the detector's 736 px: scaled as the page is
        assert bottom - top >= min(width, DET_MIN_SIDE_PX)
        # a line up to 64 px tall centred in the core is whole in the strip
        assert core0 - top >= min(64, core0) and bottom - core1 >= min(64, height - core1)


def test_a_small_page_is_detected_whole() -> None:
    assert detection_strips(825, 640) == [(0, 825, 0, 825)]
    assert detection_strips(480, 640) == [(0, 480, 0, 480)]


def test_the_receipt_read_in_strips_reads_each_line_once(
    rapid: RapidOcrEngine,
    wordscore,  # type: ignore[no-untyped-def]
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    receipt = load_image(RECEIPT)
    assert len(detection_strips(*receipt.shape[:2])) == 2
    words = rapid.recognize(receipt).words
    truth = RECEIPT_TRUTH.read_text()
    text = " ".join(w.text for w in words)
    assert wordscore.recall(truth, text) >= 0.9
    # no line twice: no word read again by another line on the same spot
    for i, a in enumerate(words):
        for b in words[i + 1 :]:
            if a.line != b.line and a.text == b.text:
                inter = max(0, min(a.box.x2, b.box.x2) - max(a.box.x, b.box.x)) * max(
                    0, min(a.box.y2, b.box.y2) - max(a.box.y, b.box.y)
                )
                assert inter < 0.5 * min(a.box.area, b.box.area), (a, b)
    # the same words as detecting the page whole (the strips' one purpose is memory)
    monkeypatch.setattr(rapidocr_engine, "DET_STRIP_PIXELS", 10**9)
    whole = " ".join(w.text for w in rapid.recognize(receipt).words)
    assert abs(wordscore.recall(truth, whole) - wordscore.recall(truth, text)) <= 0.03


# the child's own peak (VmHWM starts afresh at exec; ru_maxrss would carry the forking test
# process's peak over)
CHILD = """
import sys
from vision.image_io import load_image
from vision.memory import peak_rss_mb
from vision.ocr.rapidocr_engine import RapidOcrEngine
words = RapidOcrEngine().recognize(load_image(sys.argv[1])).words
print(len(words), peak_rss_mb())
"""


def test_the_ocr_childs_peak_on_the_receipt_is_within_the_bound(
    rapid: RapidOcrEngine,  # skips where RapidOCR is missing
) -> None:
    # a fresh interpreter holding only the engine, as the page model's child does
    proc = subprocess.run(
        [sys.executable, "-c", CHILD, str(RECEIPT)],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=ROOT,
        env={**os.environ, "OMP_THREAD_LIMIT": "1"},
    )
    assert proc.returncode == 0, proc.stderr
    words, peak_mb = proc.stdout.split()
    assert int(words) > 50
    assert float(peak_mb) <= RECEIPT_CHILD_BOUND_MB, f"peak RSS {peak_mb} MB"
