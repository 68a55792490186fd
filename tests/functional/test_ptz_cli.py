"""`fingereye ptz calibrate` and `fingereye ptz read` end to end, as a user runs them."""

from __future__ import annotations

from pathlib import Path

import cv2

from benchmarks.ptz import load_wordscore
from tests.cli_helpers import fingereye
from tests.conftest import SCANS

PHOTOTEST = SCANS / "phototest.tif"


def test_calibrate_then_read_a_page_with_the_virtual_camera(tmp_path: Path) -> None:
    calib = tmp_path / "ptz.json"
    frames = tmp_path / "frames"
    run = fingereye(
        "ptz",
        "calibrate",
        "--simulate",
        "--out",
        str(calib),
        "--json",
        "--save-frames",
        str(tmp_path / "board"),
    )
    assert run.code == 0, run.err
    doc = run.json()
    assert len(doc["views"]) == 18 and calib.exists()
    assert all(v["h1_error_px"] < 1.0 and v["h2_error_px"] < 1.0 for v in doc["views"])
    assert doc["board"]["h0_error_px"] < 1.0
    # The fitted layout: every view sees the table at 5 px/mm or more, far rows zoomed most.
    assert doc["layout"] == "fitted"
    assert min(v["px_per_mm"] for v in doc["views"]) > 5.0
    assert doc["views"][0]["zoom"] > doc["views"][-1]["zoom"] + 1.5

    annotate = tmp_path / "demo"
    run = fingereye(
        "ptz",
        "read",
        "--simulate",
        str(PHOTOTEST),
        "--lighting",
        "gradient",
        "--calib",
        str(calib),
        "--json",
        "--annotate",
        str(annotate),
        "--save-frames",
        str(frames),
    )
    assert run.code == 0, run.err
    doc = run.json()
    ws = load_wordscore()
    truth = PHOTOTEST.with_suffix(".txt").read_text()
    assert ws.accuracy(truth, doc["text"]) >= 0.95
    assert doc["braille"].strip() and all(
        0x2800 <= ord(c) < 0x2900 for c in doc["braille"] if not c.isspace()
    )
    assert set(doc["timings_ms"]) == {
        "segment",
        "assign",
        "cut",
        "pictures",
        "layout",
        "ocr",
        "order",
    }
    pictures = sorted(annotate.glob("word_*.png"))
    assert len(pictures) == len(doc["words"]) == doc["annotated"]
    first = cv2.imread(str(pictures[0]))
    assert first.shape[1] == 640 and first.shape[0] > 480  # zoom-0 frame plus the word band
    red = (first[:, :, 2] > 200) & (first[:, :, 1] < 60) & (first[:, :, 0] < 60)
    assert red.sum() > 20  # the word's red rectangle

    # The same frames replayed from a folder give the same words.
    again = fingereye("ptz", "read", "--images", str(frames), "--calib", str(calib), "--json")
    assert again.code == 0, again.err
    assert again.json()["text"] == doc["text"]

    # Calibrating from stored frames works too.
    redo = fingereye(
        "ptz",
        "calibrate",
        "--images",
        str(tmp_path / "board"),
        "--out",
        str(tmp_path / "again.json"),
        "--json",
    )
    assert redo.code == 0, redo.err
    assert len(redo.json()["views"]) == 18


def test_bad_calibration_file_is_one_line_and_exit_5(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text("{ not json")
    run = fingereye("ptz", "read", "--simulate", str(PHOTOTEST), "--calib", str(bad))
    assert run.code == 5
    assert "Traceback" not in run.err and len(run.err.strip().splitlines()) == 1


def test_an_unknown_layout_is_a_usage_error(tmp_path: Path) -> None:
    run = fingereye(
        "ptz", "calibrate", "--simulate", "--out", str(tmp_path / "c.json"), "--layout", "spiral"
    )
    assert run.code == 2 and "--layout" in run.err and not (tmp_path / "c.json").exists()


def test_source_is_required() -> None:
    run = fingereye("ptz", "read", "--calib", "x.json")
    assert run.code == 2 and "one of the arguments" in run.err


def test_bench_ptz_json_on_phototest() -> None:
    run = fingereye(
        "bench",
        "ptz",
        "--pages",
        "phototest",
        "--lighting",
        "dim",
        "--no-stitch",
        "--layout",
        "grid",
        "--json",
        timeout=300,
    )
    assert run.code == 0, run.err
    doc = run.json()
    assert doc["layout"] == "grid" and max(doc["view_zooms"]) < 5.5  # the first version's views
    (r,) = doc["runs"]
    assert r["lighting"] == "dim" and r["ours"]["accuracy"] >= 0.9
    assert r["zoom0_tesseract"]["accuracy"] < r["ours"]["accuracy"]
    assert doc["per_page"]["phototest"]["ours"]["accuracy"] == r["ours"]["accuracy"]


def test_camera_path_talks_visca_then_reports_a_missing_video_source(tmp_path: Path) -> None:
    from drivers.ptz.visca_sim import SimulatedViscaCamera

    with SimulatedViscaCamera() as sim:
        run = fingereye(
            "ptz",
            "calibrate",
            "--camera",
            sim.port,
            "--video",
            str(tmp_path / "none.avi"),
            "--out",
            str(tmp_path / "c.json"),
        )
        received = list(sim.state.received)
    assert run.code == 4, run.err
    assert "video" in run.err and len(run.err.strip().splitlines()) == 1
    assert received[:2] == [bytes.fromhex("88 30 01 ff"), bytes.fromhex("88 01 00 01 ff")]
    assert not (tmp_path / "c.json").exists()
