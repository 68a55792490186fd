"""The presenter: recognized words to braille cells and speech, by mode, at the reading speed.

Construct it from a braille output, a speech output, the liblouis wrapper and the profile's
settings, start it, feed it a page or streamed words, and listen to its events::

    presenter = Presenter(braille, speech, BrailleTranslator(2, "ueb"), PresenterSettings())
    presenter.add_listener(session_log.record)
    with presenter:
        presenter.load_page(words)
"""

from __future__ import annotations

from app.presenter.core import BadMode, Presenter, PresenterSettings
from app.presenter.events import (
    MODES,
    LineEnded,
    ModeChanged,
    PageEnded,
    Paused,
    PresenterEvent,
    SpeedChanged,
    TrackingLost,
    WordPresented,
    WordSpelled,
)
from app.presenter.pacing import BadSpeed, Pacing
from app.presenter.runner import read_page
from app.presenter.words import PageWord, ReadyWord, prepare_words, words_from_text

__all__ = [
    "MODES",
    "BadMode",
    "BadSpeed",
    "LineEnded",
    "ModeChanged",
    "Pacing",
    "PageEnded",
    "PageWord",
    "Paused",
    "Presenter",
    "PresenterEvent",
    "PresenterSettings",
    "ReadyWord",
    "SpeedChanged",
    "TrackingLost",
    "WordPresented",
    "WordSpelled",
    "prepare_words",
    "read_page",
    "words_from_text",
]
