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
    decision = _decide(recognizer, [("go", -0.10), ("hello", -0.30), ("stop", -0.25)])
    assert decision.action == Resume()


def test_go_with_stop_close_behind_is_never_go(recognizer: CommandRecognizer) -> None:
    # within the stop preference (0.03) it is a stop; up to 0.10 behind, still not a go
    assert _decide(recognizer, [("go", -0.10), ("hello", -0.30), ("stop", -0.12)]).action == (
        EmergencyStop()
    )
    assert _decide(recognizer, [("go", -0.10), ("hello", -0.30), ("stop", -0.18)]).action is None
    assert _decide(recognizer, [("up", -0.10), ("hello", -0.30), ("stop", -0.18)]).action is None
    # a command that does not resume or raise is not held back by a stop behind it
    assert _decide(recognizer, [("down", -0.10), ("hello", -0.30), ("stop", -0.18)]).action == (
        IntensityStep(-1)
    )


def test_a_lone_raise_has_no_confidence_and_is_dropped(recognizer: CommandRecognizer) -> None:
    # an n-best of one hypothesis (measured: noise bursts heard as "up" this way)
    assert _decide(recognizer, [("up", -0.10)]).action is None
    assert _decide(recognizer, [("go", -0.10)]).action is None
    assert _decide(recognizer, [("right", -0.10)]).action == Navigate("right")
    assert _decide(recognizer, [("stop", -0.10)]).action == EmergencyStop()


def test_a_raise_must_lead_the_next_other_action(recognizer: CommandRecognizer) -> None:
    # "up" only 0.03 ahead of "down": too close to raise on; 0.06 is enough
    assert _decide(recognizer, [("up", -0.10), ("down", -0.13), ("hello", -0.3)]).action is None
    assert _decide(recognizer, [("up", -0.10), ("down", -0.16), ("hello", -0.3)]).action == (
        IntensityStep(+1)
    )
    # the same action twice (two phrases) is no competitor
    assert _decide(recognizer, [("up", -0.10), ("go up", -0.101), ("hello", -0.3)]).action == (
        IntensityStep(+1)
    )
    # other commands need no lead (measured: a lead of 0.01 lost real "left"s to "back")
    assert _decide(recognizer, [("left", -0.100), ("back", -0.105), ("hello", -0.3)]).action == (
        Navigate("left")
    )


def test_stop_is_accepted_further_behind_garbage_than_anything(
    recognizer: CommandRecognizer,
) -> None:
    assert _decide(recognizer, [("hello", -0.10), ("stop", -0.35)]).action == EmergencyStop()
    assert _decide(recognizer, [("hello", -0.10), ("left", -0.35)]).action is None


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
