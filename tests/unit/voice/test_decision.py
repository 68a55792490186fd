"""The accept/reject rule on a given n-best list: asymmetric costs, "stop" first."""

from __future__ import annotations

import math
from dataclasses import dataclass

import pytest

from app.voice.commands import EmergencyStop, IntensityStep, Navigate, Resume, SpeedStep
from app.voice.recognizer import CommandRecognizer, Decision


@dataclass
class _Hyp:
    hypstr: str
    best_score: float


class _FakeDecoder:
    """Stands in for pocketsphinx after an utterance: its n-best list, as (text, ln score)."""

    def __init__(self, nbest: list[tuple[str, float]]) -> None:
        self._nbest = [_Hyp(text, math.exp(score)) for text, score in nbest]

    def hyp(self) -> _Hyp | None:
        return self._nbest[0] if self._nbest else None

    def nbest(self) -> list[_Hyp]:
        return self._nbest


def _decide(recognizer: CommandRecognizer, nbest: list[tuple[str, float]]) -> Decision:
    real = recognizer._decoder
    recognizer._decoder = _FakeDecoder(nbest)  # type: ignore[assignment]
    try:
        return recognizer._decide()
    finally:
        recognizer._decoder = real


def test_a_near_tie_between_go_and_stop_is_a_stop(recognizer: CommandRecognizer) -> None:
    # the shape of the misheard real "stop" files: go first, stop 0.006 behind
    decision = _decide(recognizer, [("go", -0.1819), ("spell", -0.1842), ("stop", -0.1876)])
    assert decision.action == EmergencyStop()


def test_a_clear_go_stays_go(recognizer: CommandRecognizer) -> None:
    decision = _decide(recognizer, [("go", -0.10), ("hello", -0.30), ("stop", -0.20)])
    assert decision.action == Resume()


def test_resuming_must_beat_garbage_but_others_may_trail_it(
    recognizer: CommandRecognizer,
) -> None:
    # the same 0.01 deficit against garbage: fine for "slower", not for "go on" or "stronger"
    assert _decide(recognizer, [("hello", -0.20), ("slower", -0.21)]).action == SpeedStep(-1)
    assert _decide(recognizer, [("banana", -0.20), ("go on", -0.21)]).action is None
    assert _decide(recognizer, [("hello", -0.20), ("stronger", -0.21)]).action is None
    assert _decide(recognizer, [("hello", -0.20), ("weaker", -0.21)]).action == IntensityStep(-1)
    # a resume must beat garbage by more than 0.05 to be accepted
    assert _decide(recognizer, [("go on", -0.17), ("hello", -0.20)]).action is None
    assert _decide(recognizer, [("go on", -0.14), ("hello", -0.20)]).action == Resume()


def test_a_path_without_acoustic_evidence_is_no_command(recognizer: CommandRecognizer) -> None:
    # pocketsphinx's fallback when pruning left nothing: score exactly 0 (exp: 1.0), one word
    assert _decide(recognizer, [("ten", 0.0)]).action is None


@pytest.mark.parametrize("garbage_lead", [0.2, 0.5])
def test_far_out_of_vocabulary_is_rejected(
    recognizer: CommandRecognizer, garbage_lead: float
) -> None:
    decision = _decide(recognizer, [("hello", -0.2), ("left", -0.2 - garbage_lead)])
    assert decision.action is None and decision.text == "left"


def test_stop_keeps_the_normal_margin(recognizer: CommandRecognizer) -> None:
    assert _decide(recognizer, [("start", -0.20), ("stop", -0.30)]).action == EmergencyStop()
    assert _decide(recognizer, [("hello", -0.20), ("go right", -0.22)]).action == Navigate("right")
