"""How words are split at line ends, per language: printed hyphens rejoined, long words broken.

Two jobs, both with the language's hyphenation dictionary (LibreOffice's patterns, shipped by
pyphen; the row in ``profiles/languages.py`` names it):

- **Rejoining.** A printed page splits words across lines ("exam-" / "ple"); OCR reads the two
  halves as two words, which braille and speech would give as two. :func:`rejoin_lines` joins
  them where the line-end hyphen was the typesetter's and keeps it where it is the word's own
  (German ``Baden-Württemberg``, English ``mother-in-law``, ``COVID-19``).
- **Breaking.** A word whose braille is wider than a refreshable display (or the glove's window)
  is broken at legal hyphenation points, with the braille hyphen, by :func:`layout_cells`; the
  pieces joined (hyphens aside) are the word's in-context braille, cell for cell.
"""

from __future__ import annotations

import logging
import re
import unicodedata
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from app.braille import BrailleTranslator, BrailleWord, Translation
from app.errors import MissingDependency
from drivers.cells import Cell
from profiles import languages
from vision.errors import MissingOcrEngine

log = logging.getLogger(__name__)

SOFT_HYPHEN = "\u00ad"
LINE_END_HYPHENS = ("-", SOFT_HYPHEN, "\u2010")  # hyphen-minus, soft hyphen, Unicode hyphen
_LETTERS = re.compile(r"[^\W\d_]+")
_PUNCT = "\"'()[]{}«»„“”‚‘’.,;:!?"


@lru_cache(maxsize=16)
def _dictionary(name: str) -> Any:
    try:
        import pyphen
    except ImportError as exc:
        raise MissingDependency("pyphen is missing: run make setup") from exc
    return pyphen.Pyphen(lang=name, left=2, right=2)


def has_dictionary(language: str) -> bool:
    """Whether the reader's language has a hyphenation dictionary (Hindi has none)."""
    return bool(languages.primary(language).hyphenation)


def legal_breaks(word: str, language: str) -> tuple[int, ...]:
    """Where ``word`` may be split at a line end: positions ``i`` (``word[:i]`` | ``word[i:]``).

    A break after a hyphen the word already has is always legal (and needs no new hyphen);
    inside a run of letters, the language's patterns decide (at least two letters either side).
    """
    row = languages.primary(language)
    points: set[int] = set()
    for i in range(1, len(word)):
        if word[i - 1] in LINE_END_HYPHENS and word[i - 1] != SOFT_HYPHEN:
            points.add(i)
    if row.hyphenation:
        dic = _dictionary(row.hyphenation)
        for m in _LETTERS.finditer(word):
            if m.end() - m.start() >= 4:
                points.update(m.start() + p for p in dic.positions(m.group()))
    return tuple(sorted(p for p in points if 0 < p < len(word)))


def _fold(word: str) -> str:
    return unicodedata.normalize("NFC", word.strip(_PUNCT)).casefold()


def language_words(language: str) -> frozenset[str] | None:
    """The reader's language's dictionary (Tesseract's word list, cached in the data folder)."""
    from app import paths
    from vision.ocr.wordlist import tesseract_words

    row = languages.primary(language)
    try:
        return tesseract_words(row.tesseract, paths.data_dir() / "wordlists")
    except MissingOcrEngine:
        return None
    except OSError as exc:  # a read-only data folder: the patterns alone decide
        log.warning("no word list for %s (%s): hyphens decided by the patterns", row.name, exc)
        return None


def _is_letter(ch: str) -> bool:
    return unicodedata.category(ch)[0] in "LM"  # marks too: Devanagari's virama and vowel signs


def _is_alnum(ch: str) -> bool:
    return unicodedata.category(ch)[0] in "LMN"


def _trailing_letters(text: str) -> str:
    n = len(text)
    while n and _is_letter(text[n - 1]):
        n -= 1
    return text[n:]


def _leading_letters(text: str) -> str:
    n = 0
    while n < len(text) and _is_letter(text[n]):
        n += 1
    return text[:n]


def join_across_lines(
    first: str,
    second: str,
    language: str,
    page_words: Iterable[str] = (),
    words: frozenset[str] | None = None,
) -> str | None:
    """The word a line ending in ``first`` (with a hyphen) and the next starting ``second`` make.

    Returns the word without the hyphen where it was the typesetter's (``exam-`` + ``ple``), with
    it where it is the word's own (``Baden-`` + ``Württemberg``), and None when the two are not
    one word split (no hyphen at the end of ``first``, nothing but punctuation by it).
    In order: a soft hyphen is dropped; a form of the word seen elsewhere on the page decides;
    a number keeps it (``COVID-19``); a form in the language's dictionary decides (the
    hyphenated one first: ``well-known`` is listed beside ``wellknown``); a capital after it or
    a hyphen before it keeps it (``E-Mail``, ``mother-in-law``); else the hyphenation patterns
    decide: dropped where the word may be hyphenated there.

    Args:
        first: the last word of a line, as read (``exam-``).
        second: the first word of the next line (``ple,``).
        language: the reader's language setting (its first language's patterns are used).
        page_words: the page's other words.
        words: the language's dictionary, case-folded (``language_words``), if there is one.
    """
    if not first or first[-1] not in LINE_END_HYPHENS or not second:
        return None
    stem = first[:-1]
    if first[-1] == SOFT_HYPHEN:
        return stem + second
    if not stem or not _is_alnum(stem[-1]) or not _is_alnum(second[0]):
        return None  # a dash ("-" alone) or punctuation by it, not a word split
    joined, hyphenated = stem + second, first + second
    seen = {_fold(w) for w in page_words}
    if _fold(joined) in seen:
        return joined
    if _fold(hyphenated) in seen:
        return hyphenated
    left_letters, right_letters = _trailing_letters(stem), _leading_letters(second)
    if not left_letters or not right_letters:
        return hyphenated  # a number by it: COVID-19, 1990-2000
    if words is not None:
        if _fold(hyphenated) in words:
            return hyphenated
        if _fold(joined) in words:
            return joined
    if right_letters[0].isupper() and not left_letters.isupper():
        return hyphenated  # no soft break puts a capital after it: Baden-Württemberg, E-Mail
    if any(h in stem for h in LINE_END_HYPHENS):
        return hyphenated  # a hyphenated compound going on: mother-in-law, c'est-à-dire
    if not has_dictionary(language):
        return joined  # a line-end hyphen is mostly the typesetter's (33 of 33 on the scans)
    if len(left_letters) in legal_breaks(left_letters + right_letters, language):
        return joined
    return hyphenated


def rejoin_lines(
    lines: Sequence[str], language: str, words: frozenset[str] | None = None
) -> list[str]:
    """Lines of a page with words split across lines by a hyphen joined onto the first line.

    The joined word ends the first line and leaves the next (a line left empty is dropped); a
    hyphen that is the word's own stays in it. ``words`` is the language's dictionary; it is
    loaded (``language_words``) when a line ends in a hyphen and none is given.
    """
    out = [ln.split() for ln in lines]
    page_words = [w for ws in out for w in ws]
    for n in range(len(out) - 1):
        if not out[n] or not out[n + 1] or out[n][-1][-1] not in LINE_END_HYPHENS:
            continue
        if words is None:
            words = language_words(language) or frozenset()
        others = [w for w in page_words if w not in (out[n][-1], out[n + 1][0])]
        joined = join_across_lines(out[n][-1], out[n + 1][0], language, others, words or None)
        if joined is not None:
            out[n][-1] = joined
            del out[n + 1][0]
    return [" ".join(ws) for ws in out if ws]


@dataclass(frozen=True)
class Row:
    """One line of a display: its cells and the text they show."""

    cells: tuple[Cell, ...]
    text: str


@lru_cache(maxsize=16)
def hyphen_cells(language: str) -> tuple[Cell, ...]:
    """The braille hyphen of the reader's language's table (as it reads inside a word)."""
    t = BrailleTranslator(1, language=language).translate("a-a")
    return tuple(c for c, src in zip(t.cells, t.input_pos, strict=False) if src == 1 and c)


def word_breaks(
    translation: Translation, word: BrailleWord, language: str
) -> list[tuple[int, int]]:
    """A word's legal breaks as (position in its text, index in its cells).

    Only where the in-context braille splits cleanly there: no contraction spans the point.
    """
    out: list[tuple[int, int]] = []
    sources = word.sources
    if len(sources) != len(word.cells):
        return out
    for i in legal_breaks(word.text, language):
        at = word.start + i
        k = sum(1 for s in sources if s < at)
        if not 0 < k < len(word.cells):
            continue
        if translation.output_pos[at] == translation.output_pos[at - 1]:
            continue  # one cell for letters on both sides: a contraction over the point
        if max(sources[:k]) < at <= min(sources[k:]):
            out.append((i, k))
    return out


Piece = tuple[tuple[Cell, ...], str]


def break_word(
    translation: Translation,
    word: BrailleWord,
    width: int,
    language: str,
    room: int | None = None,
) -> list[Piece]:
    """A word's braille in pieces of at most ``width`` cells, the first at most ``room``.

    Each piece but the last ends at a legal break, with the braille hyphen unless the word's own
    hyphen is there. When no break fits the first ``room``, the first piece is empty (the word
    starts the next row); a word with no break that fits a whole row is cut at the width.
    """
    hyphen = hyphen_cells(language)
    room = width if room is None else room
    pieces: list[Piece] = []
    cells, text = word.cells, word.text
    breaks = word_breaks(translation, word, language)
    done_cells = done_text = 0
    while len(cells) - done_cells > room:
        fitting = []
        for i, k in breaks:
            own = text[i - 1] in LINE_END_HYPHENS
            if k > done_cells and k - done_cells + (0 if own else len(hyphen)) <= room:
                fitting.append((i, k, own))
        if fitting:
            i, k, own = fitting[-1]
            piece = cells[done_cells:k] + (() if own else hyphen)
            pieces.append((piece, text[done_text:i] + ("" if own else "-")))
            done_cells, done_text = k, i
        elif room < width:
            pieces.append(((), ""))
        else:
            k = done_cells + width
            i = max(done_text, min(len(text), word.sources[k] - word.start))
            pieces.append((cells[done_cells:k], text[done_text:i]))
            done_cells, done_text = k, i
        room = width
    pieces.append((cells[done_cells:], text[done_text:]))
    return pieces


def layout_cells(translation: Translation, width: int, language: str) -> list[Row]:
    """A line's in-context braille on rows of ``width`` cells (a display's or the glove's window).

    A word that fits a row is never broken (it starts the next row when the rest of this one is
    too short: a reader pans by whole words); a word wider than a row starts one and is broken
    at legal points, cut at the width where none fits. A blank cell between words.
    """
    if width < 4:
        raise ValueError("a display needs at least 4 cells to break words")
    rows: list[Row] = []
    cells: list[Cell] = []
    texts: list[str] = []

    def end_row() -> None:
        if cells:
            rows.append(Row(tuple(cells), " ".join(texts)))
        cells.clear()
        texts.clear()

    for word in translation.words:
        if not word.cells:
            continue
        gap = 1 if cells else 0
        if len(cells) + gap + len(word.cells) <= width:
            cells.extend([0] * gap + list(word.cells))
            texts.append(word.text)
            continue
        end_row()
        *whole, (last, last_text) = break_word(translation, word, width, language)
        rows.extend(Row(piece, piece_text) for piece, piece_text in whole)
        cells.extend(last)
        texts.append(last_text)
    end_row()
    return rows
