"""`fingereye read` on real page scans and photos, judged by the team's word scorer."""

from __future__ import annotations

import wave
from pathlib import Path

import pytest

from tests.cli_helpers import fingereye
from tests.conftest import PHOTOS, SCANS

TARGETS = {"phototest": 0.98, "8071_093.3B": 0.95, "8087_054.3B": 0.95}


@pytest.mark.parametrize("page", sorted(TARGETS))
def test_word_accuracy_on_the_shared_scans(page: str, wordscore) -> None:  # type: ignore[no-untyped-def]
    run = fingereye("read", str(SCANS / f"{page}.tif"), "--json")
    assert run.code == 0, run.err
    doc = run.json()
    truth = (SCANS / f"{page}.txt").read_text()
    assert wordscore.recall(truth, doc["text"]) >= TARGETS[page]
    word = doc["words"][0]
    assert set(word) == {"text", "box", "conf", "line"}
    assert len(word["box"]) == 4
    assert doc["braille"] and all(
        0x2800 <= ord(ch) <= 0x28FF or ch == "\n" for ch in doc["braille"]
    )


def test_phototest_reads_in_order(wordscore) -> None:  # type: ignore[no-untyped-def]
    doc = fingereye("read", str(SCANS / "phototest.tif"), "--json").json()
    truth = (SCANS / "phototest.txt").read_text()
    assert wordscore.accuracy(truth, doc["text"]) >= 0.98
    assert doc["text"].startswith("This is a lot of 12 point text")
    assert doc["braille"].startswith("⠠⠹⠀⠊⠎⠀⠁⠀⠇⠕⠞")  # UEB grade 2 by default


@pytest.mark.parametrize("photo", sorted(p.name for p in PHOTOS.glob("*.png")))
def test_real_photos_return_text(photo: str) -> None:
    # auto reads each line of a curled photo with both engines: generous on a loaded machine
    run = fingereye("read", str(PHOTOS / photo), "--json", timeout=400)
    assert run.code == 0, run.err
    words = run.json()["words"]
    if photo == "docunet_14_2.png":
        # a flyer that is mostly pictures on a wooden table: about 15 words of print, and
        # the grain and paper edges must not be read out as "words" such as "4", "x", "A,"
        text = " ".join(w["text"] for w in words)
        assert "BUY ONE" in text and "GET ONE" in text and "Cleansers" in text
        assert len(words) >= 12
        assert all(any(ch.isalnum() for ch in w["text"]) for w in words)
    else:
        assert len(words) >= 20


def test_grade_1_spells_out_contractions() -> None:
    doc = fingereye("read", str(SCANS / "phototest.tif"), "--json", "--grade", "1").json()
    assert doc["braille"].startswith("⠠⠞⠓⠊⠎")


def test_audio_to_wav_is_real_speech(tmp_path: Path) -> None:
    out = tmp_path / "page.wav"
    run = fingereye(
        "read", str(SCANS / "phototest.tif"), "--mode", "audio", "--wav", str(out), "--json"
    )
    assert run.code == 0, run.err
    with wave.open(str(out)) as w:
        seconds = w.getnframes() / w.getframerate()
    # 60 words at 175 wpm is about 20 s of speech
    assert 10 < seconds < 40
    assert run.json()["speech"]["duration_s"] == pytest.approx(seconds, abs=0.01)
    assert "Audio saved" not in run.out


@pytest.mark.parametrize(
    "content, message",
    [(None, "no such image"), (b"", "empty"), (b"garbage bytes", "cannot be decoded")],
)
def test_bad_images_give_one_line_and_exit_5(
    tmp_path: Path, content: bytes | None, message: str
) -> None:
    path = tmp_path / "page.png"
    if content is not None:
        path.write_bytes(content)
    run = fingereye("read", str(path))
    assert run.code == 5
    assert "Traceback" not in run.err
    assert len(run.err.strip().splitlines()) == 1
    assert message.split()[-1] in run.err


def test_blank_page_says_so(tmp_path: Path) -> None:
    import cv2
    import numpy as np

    path = tmp_path / "blank.png"
    cv2.imwrite(str(path), np.full((300, 300), 250, np.uint8))
    run = fingereye("read", str(path))
    assert run.code == 0
    assert "No text found" in run.out


def test_curled_photo_beats_plain_tesseract(wordscore) -> None:  # type: ignore[no-untyped-def]
    import os
    import subprocess
    from pathlib import Path

    photo = PHOTOS / "docunet_1_1.png"
    truth = (Path(__file__).resolve().parents[2] / "benchmarks/data/docunet_1_1.txt").read_text()
    plain = subprocess.run(
        ["tesseract", str(photo), "-"],
        capture_output=True,
        text=True,
        env={**os.environ, "OMP_THREAD_LIMIT": "1"},
        check=True,
    ).stdout
    ours = fingereye("read", str(photo), "--json").json()["text"]
    assert wordscore.recall(truth, ours) >= 0.80
    assert wordscore.recall(truth, ours) > wordscore.recall(truth, plain) + 0.1
