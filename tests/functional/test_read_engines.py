"""`fingereye read --engine` and the profile's engine, as a user runs them."""

from __future__ import annotations

from pathlib import Path

import cv2
import pytest

from tests.cli_helpers import fingereye
from tests.conftest import SCANS
from vision.ocr.rapidocr_engine import RapidOcrEngine

OWN = Path(__file__).resolve().parents[1] / "data" / "ocr"
RECEIPT = OWN / "photos" / "docunet_4_2.png"

needs_rapidocr = pytest.mark.skipif(
    not RapidOcrEngine.check(), reason="rapidocr / onnxruntime not installed"
)


@needs_rapidocr
def test_read_with_rapidocr_gives_words_with_boxes() -> None:
    run = fingereye("read", str(SCANS / "phototest.tif"), "--engine", "rapidocr", "--json")
    assert run.code == 0, run.err
    doc = run.json()
    assert doc["engine"] == "rapidocr"
    assert doc["text"].startswith("This is a lot of 12 point text")
    assert all(len(w["box"]) == 4 and w["box"][2] < 300 for w in doc["words"])
    assert run.err == ""


@needs_rapidocr
def test_auto_reads_the_receipt_and_not_the_table(tmp_path: Path) -> None:
    run = fingereye("read", str(RECEIPT), "--json")
    assert run.code == 0, run.err
    doc = run.json()
    assert "rapidocr" in doc["engine"]
    assert "EMPIRE PAVILION" in doc["text"] and "THANK YOU" in doc["text"]
    table = tmp_path / "table.png"
    cv2.imwrite(str(table), cv2.imread(str(RECEIPT))[600:, 0:150])
    run = fingereye("read", str(table))
    assert run.code == 0, run.err
    assert run.out.strip() == "No text found on the page."


def test_the_profile_chooses_the_engine_and_the_flag_overrides_it(fe_home: Path) -> None:
    from app import paths
    from profiles.model import Profile
    from profiles.store import ProfileStore

    with ProfileStore.open(paths.database_path()) as store:
        store.create(Profile(name="ann", ocr_engine="tesseract"))
    page = str(SCANS / "phototest.tif")
    doc = fingereye("read", page, "--profile", "ann", "--json").json()
    assert doc["engine"] in ("tesserocr", "pytesseract")
    if RapidOcrEngine.check():
        doc = fingereye("read", page, "--profile", "ann", "--engine", "rapidocr", "--json").json()
        assert doc["engine"] == "rapidocr"
    run = fingereye("read", page, "--profile", "nobody")
    assert run.code != 0 and "nobody" in run.err and "Traceback" not in run.err


def test_an_unknown_engine_is_refused() -> None:
    run = fingereye("read", str(SCANS / "phototest.tif"), "--engine", "easyocr")
    assert run.code != 0 and "easyocr" in run.err
