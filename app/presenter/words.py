"""Words to present: a page (words with line numbers) translated line by line in context."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from app.braille import BrailleTranslator
from drivers.cells import Cell


@dataclass(frozen=True)
class PageWord:
    """One word as the presenter gets it; ``cells`` when already translated in context."""

    text: str
    line: int
    cells: tuple[Cell, ...] | None = None


@dataclass(frozen=True)
class ReadyWord:
    """A word with its in-context braille."""

    text: str
    line: int
    cells: tuple[Cell, ...]


def words_from_text(text: str) -> list[PageWord]:
    """The words of plain text (a file), numbered by line from 1."""
    return [
        PageWord(word, line_no)
        for line_no, line in enumerate(text.splitlines(), start=1)
        for word in line.split()
    ]


def _lines(words: Sequence[PageWord]) -> Iterable[list[PageWord]]:
    current: list[PageWord] = []
    for w in words:
        if current and w.line != current[-1].line:
            yield current
            current = []
        current.append(w)
    if current:
        yield current


def prepare_words(words: Sequence[PageWord], translator: BrailleTranslator) -> list[ReadyWord]:
    """Translate each line in context and give every word the cells it has there."""
    ready: list[ReadyWord] = []
    for line_words in _lines(words):
        todo = [w for w in line_words if w.cells is None]
        sliced: list[tuple[Cell, ...]] = []
        if todo:
            translation = translator.translate(" ".join(w.text for w in line_words))
            sliced = [bw.cells for bw in translation.words]
            # A word holding a space slices into two: then translate word by word instead.
            if len(sliced) != len(line_words):
                sliced = [translator.translate(w.text).cells for w in line_words]
        for i, w in enumerate(line_words):
            cells = w.cells if w.cells is not None else sliced[i]
            ready.append(ReadyWord(w.text, w.line, tuple(cells)))
    return ready
