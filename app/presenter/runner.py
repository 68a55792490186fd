"""Reading a whole page through the presenter and waiting for it: what the demo needs."""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from typing import Protocol

from app.braille import BrailleTranslator
from app.presenter.core import Presenter, PresenterSettings
from app.presenter.events import PageEnded, PresenterEvent, WordPresented
from app.presenter.words import PageWord
from drivers.braille_out.base import BrailleOutput
from drivers.cells import Cell
from drivers.speech.base import SpeechOutput


class WordLike(Protocol):
    """Anything with a word's text and line, and optionally its in-context cells."""

    @property
    def text(self) -> str: ...

    @property
    def line(self) -> int: ...


def read_page(
    words: Sequence[WordLike],
    braille: BrailleOutput,
    speech: SpeechOutput,
    settings: PresenterSettings,
    translator: BrailleTranslator | None = None,
    seconds: float | None = None,
) -> int:
    """Present the words until the page ends (or ``seconds`` pass); returns how many were given.

    Words may carry ``cells`` (e.g. the demo's DemoWord) which are then used as they are.
    """
    page = [PageWord(w.text, w.line, _cells_of(w)) for w in words]
    presented: list[int] = []
    ended = threading.Event()

    def listen(event: PresenterEvent) -> None:
        if isinstance(event, WordPresented):
            presented.append(event.index)
        elif isinstance(event, PageEnded):
            ended.set()

    presenter = Presenter(braille, speech, translator, settings)
    presenter.add_listener(listen)
    with presenter:
        presenter.load_page(page)
        deadline = None if seconds is None else time.monotonic() + seconds
        while not ended.is_set():
            remaining = None if deadline is None else deadline - time.monotonic()
            if remaining is not None and remaining <= 0:
                break
            ended.wait(0.1 if remaining is None else min(0.1, remaining))
    return len(presented)


def _cells_of(word: WordLike) -> tuple[Cell, ...] | None:
    cells = getattr(word, "cells", None)
    return tuple(cells) if cells is not None else None
