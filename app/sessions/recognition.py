"""The braille-recognition test: random letters or words on the glove, answered by keyboard.

Letters and words are shown uncontracted (grade 1, one cell per letter, as recognition studies
do), one cell at a time. The response time runs from the end of the stimulus (when the question
is asked) to the answer. Accuracy, the confusion matrix and every trial are kept per test (and
per session when a session id is given).
"""

from __future__ import annotations

import json
import random
import sqlite3
import string
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from app.sessions.errors import CalibrationAborted
from app.sessions.repository import clinician as repo
from app.sessions.stimulator import STOP_WORDS, AnswerSource, Stimulator
from profiles.db import transaction

_DOTS = {
    "a": (1,), "b": (1, 2), "c": (1, 4), "d": (1, 4, 5), "e": (1, 5), "f": (1, 2, 4),
    "g": (1, 2, 4, 5), "h": (1, 2, 5), "i": (2, 4), "j": (2, 4, 5), "w": (2, 4, 5, 6),
}  # fmt: skip
# k-t add dot 3 to a-j; u v x y z add dots 3 and 6 to a-e (w is the French exception).
for _base, _row in zip("abcdefghij", "klmnopqrst", strict=True):
    _DOTS[_row] = (*_DOTS[_base], 3)
for _base, _row in zip("abcde", "uvxyz", strict=True):
    _DOTS[_row] = (*_DOTS[_base], 3, 6)
LETTER_CELLS: dict[str, int] = {k: sum(1 << (d - 1) for d in v) for k, v in sorted(_DOTS.items())}
CELL_LETTERS: dict[int, str] = {v: k for k, v in LETTER_CELLS.items()}

# Short common words for the word test (uncontracted, so each is spelt out cell by cell).
WORDS: tuple[str, ...] = (
    "cat", "dog", "sun", "hat", "map", "pen", "cup", "box", "red", "bed", "fish", "milk",
    "book", "tree", "rain", "hand", "door", "bird", "cake", "ring", "lamp", "wind", "moon",
    "jump", "quiz", "zero", "yes", "vine", "kite", "glow",
)  # fmt: skip
PROMPT = "What was it? Type it and press enter."


@dataclass(frozen=True)
class RecognitionTrial:
    presented: str
    answered: str
    correct: bool
    response_s: float
    via: str
    t_unix_s: float


@dataclass
class RecognitionResult:
    kind: str
    trials: list[RecognitionTrial] = field(default_factory=list)

    @property
    def accuracy(self) -> float:
        return sum(t.correct for t in self.trials) / len(self.trials) if self.trials else 0.0

    @property
    def mean_response_s(self) -> float | None:
        times = [t.response_s for t in self.trials]
        return sum(times) / len(times) if times else None

    def confusion(self) -> dict[str, dict[str, int]]:
        """presented -> answered -> count; for words, letter by letter where lengths agree."""
        matrix: dict[str, dict[str, int]] = {}

        def add(shown: str, said: str) -> None:
            row = matrix.setdefault(shown, {})
            row[said] = row.get(said, 0) + 1

        for t in self.trials:
            if self.kind == "letters" or len(t.presented) != len(t.answered):
                add(t.presented, t.answered)
            else:
                for shown, said in zip(t.presented, t.answered, strict=True):
                    add(shown, said)
        return matrix

    def as_json(self) -> dict[str, object]:
        return {
            "kind": self.kind,
            "trials": len(self.trials),
            "accuracy": round(self.accuracy, 4),
            "mean_response_s": None
            if self.mean_response_s is None
            else round(self.mean_response_s, 3),
            "confusion": self.confusion(),
        }


def cells_for(item: str) -> list[int]:
    try:
        return [LETTER_CELLS[c] for c in item.lower()]
    except KeyError as exc:
        raise ValueError(f"{item!r} has a character that is not a letter a-z") from exc


def run_recognition_test(
    stimulator: Stimulator,
    answers: AnswerSource,
    kind: str = "letters",
    count: int = 20,
    rng: random.Random | None = None,
    cell_s: float = 1.0,
    gap_s: float = 0.3,
    items: Sequence[str] | None = None,
    intensity_ma: float | None = None,
    on_trial: Callable[[RecognitionTrial], None] | None = None,
) -> RecognitionResult:
    """Present ``count`` random letters or words and collect the answers."""
    if kind not in ("letters", "words"):
        raise ValueError(f"unknown test kind {kind!r}: letters or words")
    if count < 1:
        raise ValueError("a test needs at least one trial")
    rng = rng or random.Random()
    pool = list(items) if items else list(string.ascii_lowercase if kind == "letters" else WORDS)
    for item in pool:
        cells_for(item)
    result = RecognitionResult(kind)
    try:
        if intensity_ma is not None:
            stimulator.set_intensity_ma(intensity_ma)
        for _ in range(count):
            item = rng.choice(pool)
            for cell in cells_for(item):
                stimulator.present_cell(cell, cell_s)
                stimulator.present_cell(0, gap_s)  # a blank between cells so each is felt alone
            answer = answers.ask(PROMPT, None)
            if answer.text in STOP_WORDS:
                raise CalibrationAborted("recognition test stopped")
            said = answer.text.strip().lower()
            trial = RecognitionTrial(
                item, said, said == item, answer.response_s, answer.via, time.time()
            )
            result.trials.append(trial)
            if on_trial is not None:
                on_trial(trial)
    finally:
        stimulator.stop()
    return result


def store_recognition(
    conn: sqlite3.Connection, user: str, result: RecognitionResult, session_id: int | None = None
) -> int:
    """Keep a test and its trials; returns the test's id."""
    with transaction(conn):
        test_id = repo.add_recognition_test(
            conn,
            user,
            session_id,
            result.kind,
            result.trials[0].t_unix_s if result.trials else time.time(),
            result.accuracy,
            result.mean_response_s,
            json.dumps(result.confusion(), sort_keys=True),
            [
                (t.t_unix_s, t.presented, t.answered, int(t.correct), t.response_s, t.via)
                for t in result.trials
            ],
        )
    return test_id


def recognition_history(conn: sqlite3.Connection, user: str) -> list[dict[str, object]]:
    return [
        {
            "id": r[0],
            "session_id": r[1],
            "kind": r[2],
            "started_unix_s": r[3],
            "accuracy": r[4],
            "mean_response_s": r[5],
            "confusion": json.loads(r[6]),
        }
        for r in repo.recognition_rows(conn, user)
    ]
