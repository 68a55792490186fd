"""The headless demo reads the bundled page to braille and speech and ends by itself."""

from __future__ import annotations

import itertools
import time

from app.braille import BrailleTranslator
from app.demo import page_words, run_demo, sample_page_path
from drivers.braille_out.base import RecordingBraille
from drivers.speech.base import RecordingSpeech
from tests.cli_helpers import fingereye


def test_demo_ends_by_itself_within_its_bound() -> None:
    t0 = time.monotonic()
    run = fingereye("demo", "--headless", "--seconds", "3", "--wpm", "120", timeout=60)
    elapsed = time.monotonic() - t0
    assert run.code == 0, run.err
    assert elapsed < 30
    lines = [ln for ln in run.out.splitlines() if ln.strip()]
    assert lines[0] == "⠠⠹  This"
    assert 3 <= len(lines) <= 8  # about two words a second for three seconds


def test_demo_presents_words_in_order_to_braille_and_speech() -> None:
    words = page_words(sample_page_path())
    braille, speech = RecordingBraille(), RecordingSpeech()
    presented = run_demo(words[:6], braille, speech, reading_speed_wpm=400)
    assert presented == 6
    assert speech.texts == ["This", "is", "a", "lot", "of", "12"]
    shown = [s for s in braille.shown if s.cells]
    assert [s.text for s in shown] == speech.texts
    expected = BrailleTranslator().translate("This is a lot of 12").words
    assert [s.cells for s in shown] == [w.cells for w in expected]
    gaps = [b.t_s - a.t_s for a, b in itertools.pairwise(shown)]
    assert all(g >= 60 / 400 * 0.9 for g in gaps)  # paced, not dumped at once


def test_demo_json_summary() -> None:
    run = fingereye("demo", "--headless", "--seconds", "1", "--wpm", "300", "--json", timeout=60)
    doc = run.json()
    assert doc["words_on_page"] >= 55 and 1 <= doc["words_presented"] < doc["words_on_page"]
