"""Comfort questions, adverse reports, and the glue that logs a session around reading."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.sessions import events as ev
from app.sessions.adapters import LoggingBraille, logged_session
from app.sessions.prompts import QUESTION, ComfortPrompter, parse_rating, report_adverse
from drivers.braille_out.base import RecordingBraille
from drivers.speech.base import RecordingSpeech


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_comfort_is_asked_every_interval_and_answered_by_key_or_voice() -> None:
    clock, speech, got = Clock(), RecordingSpeech(), []
    p = ComfortPrompter(600, speech, got.append, clock)
    clock.t = 599
    assert not p.tick()
    clock.t = 600
    assert p.tick() and speech.texts == [QUESTION]
    clock.t = 610
    assert not p.tick()  # waiting for the answer, not asking again
    assert p.answer("7") is None and p.waiting  # not a rating
    assert p.answer("4") == ev.ComfortRating(4, "key", got[0].t_unix_s)
    clock.t = 1200
    assert not p.tick()  # a full interval after the answer, not after the question
    clock.t = 1210
    assert p.tick()
    clock.t = 1240
    p.tick()  # one reminder after 30 s of silence
    assert speech.texts.count(QUESTION) == 3
    p.answer("two", via="voice")
    assert [(r.rating, r.via) for r in got] == [(4, "key"), (2, "voice")]


def test_parse_rating() -> None:
    assert [parse_rating(t) for t in ("1", " 5 ", "Three", "0", "6", "fine")] == [
        1, 5, 3, None, None, None,
    ]  # fmt: skip


def test_pain_stops_stimulation_before_it_is_logged() -> None:
    order: list[str] = []
    got: list[object] = []

    def record(r: object) -> None:
        order.append(type(r).__name__)
        got.append(r)

    report_adverse(record, "pain", "sharp", emergency_stop=lambda: order.append("stop"))
    assert order == ["stop", "EmergencyStop", "AdverseEvent"]
    report_adverse(record, "redness", "faint", emergency_stop=lambda: order.append("stop"))
    assert order[-1] == "AdverseEvent" and order.count("stop") == 1
    with pytest.raises(ValueError):
        report_adverse(record, "itch")


def test_a_logged_session_records_the_words_shown(db_path: Path, reader) -> None:
    shown = RecordingBraille()
    with logged_session(db_path, "ana", {"grade": 2}, "braille", RecordingSpeech()) as session:
        braille = LoggingBraille(shown, session)
        braille.show((1, 3), "ab")
        braille.show(())
        braille.show((9,), "i")
    assert [s.text for s in shown.shown] == ["ab", None, "i"]  # the user got every cell
    assert reader("SELECT word, cells FROM words ORDER BY rowid") == [("ab", "1 3"), ("i", "9")]
    assert reader("SELECT user, mode, end_reason FROM sessions") == [("ana", "braille", "ended")]


def test_an_interrupted_session_says_so(db_path: Path, reader) -> None:
    with pytest.raises(KeyboardInterrupt), logged_session(db_path, "ana", {}, "audio"):
        raise KeyboardInterrupt
    assert reader("SELECT end_reason FROM sessions") == [("interrupted",)]
