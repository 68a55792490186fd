"""A page's words in another braille grade or code (line by line, in context)."""

from __future__ import annotations

from collections.abc import Sequence

from app.braille import BrailleTranslator
from app.demo import DemoWord
from app.presenter.words import PageWord, prepare_words


def retranslate(words: Sequence[DemoWord], grade: int, code: str) -> list[DemoWord]:
    """The same words with the cells of ``grade`` and ``code``."""
    translator = BrailleTranslator(grade, code)
    ready = prepare_words([PageWord(w.text, w.line) for w in words], translator)
    return [DemoWord(r.text, r.cells, r.line) for r in ready]
