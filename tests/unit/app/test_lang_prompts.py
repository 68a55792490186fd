"""The questions a reader hears during a session (the comfort question, the guided
calibration's questions and its outcome) come from the catalogue, so a French reader hears
them in French; English is unchanged."""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import pytest

from app import i18n
from app.reading.calibration import _stopped_phrase
from app.sessions.calibration import calibrate
from app.sessions.errors import CalibrationAborted
from app.sessions.prompts import QUESTION, ComfortPrompter
from app.sessions.stimulator import Answer
from drivers.speech.base import RecordingSpeech


@pytest.fixture
def french() -> Iterator[None]:
    assert i18n.use("fr")
    yield
    i18n.use("en")


class _Glove:
    def set_intensity_ma(self, intensity_ma: float, electrode: int | None = None) -> None:
        pass

    def present_cell(self, cell: int, duration_s: float) -> None:
        pass

    def stop(self) -> None:
        pass


class _Answers:
    """Says "no" (never felt) until the staircase gives up; keeps every question asked."""

    def __init__(self) -> None:
        self.asked: list[str] = []

    def ask(self, prompt: str, choices: Sequence[str] | None = None) -> Answer:
        self.asked.append(prompt)
        return Answer("stop" if len(self.asked) > 3 else "no", "key", 0.5)


def _comfort_said() -> list[str]:
    speech = RecordingSpeech()
    now = [0.0]
    prompter = ComfortPrompter(
        interval_s=60, speech=speech, record=lambda r: None, clock=lambda: now[0]
    )
    now[0] = 61.0
    assert prompter.tick()
    prompter.answer("4")
    return speech.texts


def test_the_comfort_question_is_english_by_default() -> None:
    assert _comfort_said() == [QUESTION, "Comfort 4 noted."]


def test_a_french_reader_hears_the_comfort_question_in_french(french: None) -> None:
    said = _comfort_said()
    assert said[0].startswith("La stimulation est-elle confortable ?")
    assert said[1] == "Confort 4 noté."


def test_a_french_reader_hears_the_calibration_questions_in_french(french: None) -> None:
    answers = _Answers()
    with pytest.raises(CalibrationAborted):  # "stop" ends the run
        calibrate(_Glove(), answers, ceiling_ma=2.0, present_s=0.0)
    felt = "L'avez-vous senti ? Y pour oui, N pour non."
    assert answers.asked and all(q == felt for q in answers.asked)
    assert _stopped_phrase("timeout") == (
        "Calibrage guidé arrêté : pas de réponse depuis 2 minutes ; rien n'a été enregistré."
    )


def test_the_followers_states_are_said_in_the_readers_language(french: None) -> None:
    """A finger drifting off its line is said in French to a French reader (it was English)."""
    from app.reading.backend import EventKind, ReadingEvent, ReadingState, Tracking
    from app.reading.phrases import event_phrase

    def spoken(tracking: Tracking) -> str | None:
        return event_phrase(ReadingEvent(EventKind.TRACKING, ReadingState(tracking=tracking)))

    assert spoken(Tracking.DRIFT_ABOVE) == "au-dessus de la ligne"
    assert spoken(Tracking.CAMERA_DARK) == "caméra trop sombre"
    i18n.use("en")
    assert spoken(Tracking.DRIFT_ABOVE) == "drifting above the line"
