"""The headless demo reads the bundled page to braille and speech and ends by itself."""

from __future__ import annotations

import itertools
import time

from app.braille import BrailleTranslator
from app.demo import page_words, run_demo, sample_page_path
from app.presenter import PresenterSettings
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
    settings = PresenterSettings(mode="both", reading_speed_wpm=400)
    presented = run_demo(words[:6], braille, speech, settings)
    assert presented == 6
    assert speech.texts == ["This", "is", "a", "lot", "of", "12"]
    shown = [s for s in braille.shown if s.cells]
    assert [s.text for s in shown] == speech.texts
    expected = BrailleTranslator().translate("This is a lot of 12").words
    assert [s.cells for s in shown] == [w.cells for w in expected]
    gaps = [b.t_s - a.t_s for a, b in itertools.pairwise(shown)]
    # paced by the presenter (longer words take longer), not dumped at once
    assert all(g >= 0.03 for g in gaps)
    assert shown[-1].t_s - shown[0].t_s >= 0.3


def test_demo_json_summary() -> None:
    run = fingereye("demo", "--headless", "--seconds", "1", "--wpm", "300", "--json", timeout=60)
    doc = run.json()
    assert doc["words_on_page"] >= 55 and 1 <= doc["words_presented"] < doc["words_on_page"]


def test_headless_demo_stimulates_the_simulated_glove_and_logs_the_session(fe_home) -> None:  # type: ignore[no-untyped-def]
    import sqlite3

    run = fingereye("demo", "--headless", "--seconds", "3", "--wpm", "120", "--json", timeout=60)
    assert run.code == 0, run.err
    assert run.json()["glove"] == "simulated"
    db = sqlite3.connect(fe_home / "data" / "fingereye.sqlite3")
    words = [r[0] for r in db.execute("SELECT word FROM words ORDER BY rowid")]
    assert words[:3] == ["This", "is", "a"]
    # the glove's per-second telemetry reached the log: current actually flowed, within limits
    currents = [r[0] for r in db.execute("SELECT max_current_ma FROM electrode_samples")]
    assert currents and 0 < max(currents) <= 10.0
