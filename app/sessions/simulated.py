"""A simulated participant: a stimulator and an answer source with a psychometric function.

Used by the tests and the demo to run calibration and the recognition test with no glove and no
person: the probability of feeling a stimulus rises as a logistic curve around the participant's
threshold, and of finding it too strong around their comfort maximum.
"""

from __future__ import annotations

import math
import random
from collections.abc import Sequence
from dataclasses import dataclass, field

from app.sessions.recognition import CELL_LETTERS
from app.sessions.stimulator import Answer

MIRRORS = {
    "d": "f",
    "f": "d",
    "e": "i",
    "i": "e",
    "h": "j",
    "j": "h",
    "r": "w",
    "w": "r",
    "n": "z",
    "z": "n",
    "s": "t",
    "t": "s",
    "o": "p",
    "p": "o",
}


@dataclass
class SimulatedParticipant:
    threshold_ma: float = 1.5
    comfort_max_ma: float = 4.0
    spread_ma: float = 0.1  # the psychometric slope: how fuzzy the judgement is
    letter_accuracy: float = 0.9
    seed: int = 0
    response_s: float = 0.8
    intensity_ma: float = 0.0
    presented: list[tuple[int, float]] = field(default_factory=list)  # (cell, current it had)
    max_intensity_seen_ma: float = 0.0
    stops: int = 0
    _rng: random.Random = field(init=False)
    _asked: int = 0

    def __post_init__(self) -> None:
        self._rng = random.Random(self.seed)

    # Stimulator
    def set_intensity_ma(self, intensity_ma: float, electrode: int | None = None) -> None:
        self.intensity_ma = intensity_ma

    def present_cell(self, cell: int, duration_s: float) -> None:
        self.presented.append((cell, self.intensity_ma))
        if cell:
            self.max_intensity_seen_ma = max(self.max_intensity_seen_ma, self.intensity_ma)

    def stop(self) -> None:
        self.stops += 1
        self.intensity_ma = 0.0

    def _p(self, centre_ma: float) -> float:
        z = (self.intensity_ma - centre_ma) / self.spread_ma
        return 1.0 / (1.0 + math.exp(-max(-50.0, min(50.0, z))))

    # AnswerSource
    def ask(self, prompt: str, choices: Sequence[str] | None = None) -> Answer:
        p = prompt.lower()
        if "feel" in p:
            felt = self._rng.random() < self._p(self.threshold_ma)
            return Answer("yes" if felt else "no", "key", self.response_s)
        if "comfortable" in p:
            too_strong = self._rng.random() < self._p(self.comfort_max_ma)
            return Answer("no" if too_strong else "yes", "key", self.response_s)
        # A recognition trial: read back the cells felt since the last question, mistaking a
        # letter now and then for its mirror image, the confusion braille readers make most.
        cells = [c for c, ma in self.presented[self._asked :] if c and ma >= self.threshold_ma]
        self._asked = len(self.presented)
        letters = []
        for cell in cells:
            letter = CELL_LETTERS.get(cell, "?")
            if self._rng.random() >= self.letter_accuracy:
                letter = MIRRORS.get(letter, letter)
            letters.append(letter)
        text = "".join(letters)
        return Answer(text, "key", self.response_s + 0.1 * len(text))
