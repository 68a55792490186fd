"""The braille-recognition test: cells on the glove, answers, accuracy, confusions, storage."""

from __future__ import annotations

import json
import random
import sqlite3

import pytest

from app.sessions.recognition import (
    LETTER_CELLS,
    recognition_history,
    run_recognition_test,
    store_recognition,
)
from app.sessions.simulated import SimulatedParticipant
from app.sessions.stimulator import KeyboardAnswers
from drivers.cells import cell_from_dots


def test_letter_cells_are_standard_braille() -> None:
    assert LETTER_CELLS["a"] == cell_from_dots([1])
    assert LETTER_CELLS["k"] == cell_from_dots([1, 3])
    assert LETTER_CELLS["w"] == cell_from_dots([2, 4, 5, 6])
    assert LETTER_CELLS["z"] == cell_from_dots([1, 3, 5, 6])
    assert len(set(LETTER_CELLS.values())) == 26


def test_a_perfect_reader_scores_everything(conn: sqlite3.Connection) -> None:
    p = SimulatedParticipant(letter_accuracy=1.0, seed=1)
    p.set_intensity_ma(3.0)
    result = run_recognition_test(p, p, "letters", 30, random.Random(4))
    assert result.accuracy == 1.0
    shown = [c for c, _ma in p.presented if c]
    assert len(shown) == 30 and all(c in LETTER_CELLS.values() for c in shown)
    assert all(row == {k: v} for k, row in result.confusion().items() for v in row.values())


def test_mistakes_show_in_the_confusion_matrix_and_are_stored(conn: sqlite3.Connection) -> None:
    p = SimulatedParticipant(letter_accuracy=0.6, seed=2)
    result = run_recognition_test(
        p, p, "letters", 200, random.Random(1), items=["d", "e"], intensity_ma=3.0
    )
    assert 0.45 <= result.accuracy <= 0.75
    m = result.confusion()
    assert set(m) == {"d", "e"}
    assert m["d"].get("f", 0) > 0 and m["e"].get("i", 0) > 0  # the mirror-image mistakes
    assert sum(sum(r.values()) for r in m.values()) == 200
    assert result.mean_response_s == pytest.approx(0.9)
    test_id = store_recognition(conn, "ana", result)
    rows = conn.execute(
        "SELECT COUNT(*), SUM(correct) FROM recognition_trials WHERE test_id = ?", (test_id,)
    ).fetchone()
    assert rows[0] == 200 and rows[1] == sum(t.correct for t in result.trials)
    [h] = recognition_history(conn, "ana")
    assert h["accuracy"] == pytest.approx(result.accuracy)
    assert h["confusion"] == json.loads(json.dumps(m))


def test_words_are_spelt_cell_by_cell_and_answered_by_keyboard() -> None:
    p = SimulatedParticipant()
    typed = iter(["cat", "dgo"])
    result = run_recognition_test(
        p, KeyboardAnswers(lambda: next(typed)), "words", 2, random.Random(0), items=["cat", "dog"]
    )
    presented = [t.presented for t in result.trials]
    assert [t.answered for t in result.trials] == ["cat", "dgo"]
    assert [t.correct for t in result.trials] == [
        w == a for w, a in zip(presented, ["cat", "dgo"], strict=True)
    ]
    assert all(t.via == "key" and t.response_s >= 0 for t in result.trials)
    cells = [c for c, _ma in p.presented if c]
    assert cells == [LETTER_CELLS[ch] for word in presented for ch in word]
    assert p.stops == 1  # stimulation stops when the test ends
    assert result.as_json()["trials"] == 2
