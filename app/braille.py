"""The one liblouis wrapper: text to braille cells with the text<->braille position maps.

Text is translated in context (a line or a sentence) and sliced per word with liblouis' position
maps, so each word carries the capital and numeric indicators and contractions it has in context.
Braille typed on a keyboard (Unicode braille, cells, or the table's braille ASCII) is
back-translated here too. UEB is the default code; EBAE (``en-us-g1/g2``) where a profile asks.
Other languages take their tables from their row in ``profiles/languages.py``.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

from app.errors import MissingDependency, UsageError
from drivers.cells import UNICODE_BRAILLE_BASE, Cell, check_cell, from_unicode, to_unicode
from profiles import languages
from profiles.errors import InvalidSetting

CODES = ("ueb", "ebae")
GRADES = (1, 2)
# liblouis numbers emphasis classes by their order in the table (bit i for the i-th
# ``emphclass``); UEB and EBAE both declare italic, underline, bold first.
EMPHASIS: dict[str, int] = {"italic": 1, "underline": 2, "bold": 4}
TABLES: dict[tuple[str, int], str] = {
    ("ueb", 1): "en-ueb-g1.ctb",
    ("ueb", 2): "en-ueb-g2.ctb",
    ("ebae", 1): "en-us-g1.ctb",
    ("ebae", 2): "en-us-g2.ctb",
}


@dataclass(frozen=True)
class BrailleWord:
    """One word of the text and the braille it has in context."""

    text: str
    start: int  # position in the input text
    end: int
    cells: tuple[Cell, ...]
    # for each cell, the input character it came from (as Translation.input_pos)
    sources: tuple[int, ...] = field(default=(), compare=False)

    @property
    def unicode(self) -> str:
        return to_unicode(self.cells)


@dataclass(frozen=True)
class BackTranslation:
    """Text recovered from braille, with the braille<->text position maps."""

    cells: tuple[Cell, ...]
    text: str
    input_pos: tuple[int, ...]  # for each output character, the braille cell it came from
    output_pos: tuple[int, ...]  # for each braille cell, its first output character


@dataclass(frozen=True)
class Translation:
    text: str
    cells: tuple[Cell, ...]
    input_pos: tuple[int, ...]  # for each braille cell, the input character it came from
    output_pos: tuple[int, ...]  # for each input character, its first braille cell
    words: tuple[BrailleWord, ...]

    @property
    def unicode(self) -> str:
        return to_unicode(self.cells)


def _louis() -> Any:
    try:
        import louis
    except ImportError as exc:
        raise MissingDependency(
            "liblouis' Python module is missing: install Debian's python3-louis "
            "(never PyPI's unrelated 'louis')"
        ) from exc
    if not hasattr(louis, "translate"):
        raise MissingDependency("the 'louis' module found is not liblouis: remove PyPI's 'louis'")
    return louis


def table_for(grade: int, code: str = "ueb", language: str = languages.DEFAULT) -> str:
    """The liblouis table list for a grade: English by code (UEB, EBAE), others by language."""
    try:
        row = languages.primary(language)
    except InvalidSetting as exc:
        raise UsageError(str(exc)) from exc
    if row.code != "en":
        return row.table_for(int(grade))
    key = (code.lower(), int(grade))
    if key not in TABLES:
        raise UsageError(f"no braille table for code {code!r} grade {grade}: use ueb|ebae, 1|2")
    return TABLES[key]


@lru_cache(maxsize=8)
def _check_table(table: str) -> None:
    louis = _louis()
    try:
        louis.checkTable([table])
    except RuntimeError as exc:
        raise MissingDependency(
            f"liblouis table {table} is missing: install liblouis-data"
        ) from exc


_WORD = re.compile(r"\S+")


class BrailleTranslator:
    """Translate text with one liblouis table (UEB grade 2 by default, or the language's)."""

    def __init__(
        self, grade: int = 2, code: str = "ueb", language: str = languages.DEFAULT
    ) -> None:
        self.grade = int(grade)
        self.code = code.lower()
        self.language = languages.primary(language).code if language else languages.DEFAULT
        self.table = table_for(self.grade, self.code, self.language)
        _check_table(self.table)
        self._louis = _louis()

    def translate(self, text: str, typeform: Sequence[int] | None = None) -> Translation:
        """Braille of ``text`` in context, with position maps and per-word slices.

        Args:
            text: a line or sentence (translate in context, not word by word).
            typeform: optional emphasis per input character (``EMPHASIS`` bits).
        """
        louis = self._louis
        if not text:
            return Translation("", (), (), (), ())
        forms = None
        if typeform is not None:
            if len(typeform) != len(text):
                raise UsageError("typeform must give one emphasis value per character")
            forms = [int(v) for v in typeform]
        out, in_pos, out_pos, _cursor = louis.translate(
            [self.table], text, typeform=forms, mode=louis.dotsIO | louis.ucBrl
        )
        cells = tuple(from_unicode(out))
        in_pos_t = tuple(int(p) for p in in_pos[: len(cells)])
        out_pos_t = tuple(int(p) for p in out_pos[: len(text)])
        words = tuple(self._slice_words(text, cells, in_pos_t))
        return Translation(text, cells, in_pos_t, out_pos_t, words)

    @staticmethod
    def _slice_words(
        text: str, cells: tuple[Cell, ...], in_pos: tuple[int, ...]
    ) -> list[BrailleWord]:
        # One pass over the text and one over the cells (linear: a 100k-character line took
        # over two minutes when each word scanned every cell).
        matches = list(_WORD.finditer(text))
        owner = _owners(len(text), [(m.start(), m.end()) for m in matches])
        buckets: list[list[Cell]] = [[] for _ in matches]
        sources: list[list[int]] = [[] for _ in matches]
        for c, src in zip(cells, in_pos, strict=False):
            # Every braille cell whose source character lies inside the word belongs to it;
            # indicators (capital, numeric) map to the first character of what they mark.
            if c != 0 and owner and owner[min(max(src, 0), len(owner) - 1)] >= 0:
                k = owner[min(max(src, 0), len(owner) - 1)]
                buckets[k].append(c)
                sources[k].append(src)
        return [
            BrailleWord(m.group(), m.start(), m.end(), tuple(bucket), tuple(srcs))
            for m, bucket, srcs in zip(matches, buckets, sources, strict=True)
        ]

    def translate_line_words(self, words: Sequence[str]) -> list[tuple[Cell, ...]]:
        """Each word's cells as it reads in its line: the line translated once, in context.

        Returns one entry per word of ``words`` (joined by single spaces), whatever the word
        holds, so a caller can look cells up by the word's position on the line.
        """
        spans: list[int] = []  # each word's start in the joined line
        pos = 0
        for word in words:
            spans.append(pos)
            pos += len(word) + 1
        line = " ".join(words)
        out: list[list[Cell]] = [[] for _ in words]
        if not line.strip():
            return [() for _ in words]
        t = self.translate(line)
        owner = _owners(
            len(line), [(start, start + len(w)) for start, w in zip(spans, words, strict=True)]
        )
        for cell, src in zip(t.cells, t.input_pos, strict=False):
            # Indicators map to the first character they mark; a cell liblouis writes for a
            # space (a number's unit sign, a dash) goes with the word after it.
            k = owner[min(max(src, 0), len(owner) - 1)]
            if cell != 0 and k >= 0:
                out[k].append(cell)
        return [tuple(c) for c in out]

    def translate_words(self, text: str) -> list[BrailleWord]:
        return list(self.translate(text).words)

    def back_translate(self, braille: str | Sequence[Cell]) -> BackTranslation:
        """Text of braille typed by the user.

        Args:
            braille: cells, Unicode braille (U+2800 block, spaces allowed) or the table's braille
                ASCII (as a braille keyboard in ASCII mode types it, e.g. ``,! cat``).
        """
        cells = (
            self.cells_of(braille) if isinstance(braille, str) else [check_cell(c) for c in braille]
        )
        if not cells:
            return BackTranslation((), "", (), ())
        louis = self._louis
        # In dotsIO mode liblouis reads each cell as 0x8000 | dots (its LOU_DOTS bit).
        dots = "".join(chr(0x8000 | c) for c in cells)
        text, in_pos, out_pos, _cursor = louis.backTranslate([self.table], dots, mode=louis.dotsIO)
        return BackTranslation(
            tuple(cells),
            text,
            tuple(int(p) for p in in_pos[: len(text)]),
            tuple(int(p) for p in out_pos[: len(cells)]),
        )

    def cells_of(self, braille: str) -> list[Cell]:
        """Cells of Unicode braille, or of braille ASCII in this table's display."""
        if all(c == " " or _is_unicode_braille(c) for c in braille):
            return from_unicode(braille)
        louis = self._louis
        try:
            dots = louis.charToDots([self.table], braille, mode=louis.ucBrl)
        except RuntimeError as exc:  # liblouis refuses characters its display does not define
            raise UsageError(f"{braille!r} is not braille in {self.table}") from exc
        return from_unicode(dots)

    def ascii_of(self, cells: Sequence[Cell]) -> str:
        """Braille ASCII of cells in this table's display (as liblouis' own specs write it)."""
        if not cells:
            return ""
        return str(self._louis.dotsToChar([self.table], to_unicode(cells)))


def _owners(length: int, spans: Sequence[tuple[int, int]]) -> list[int]:
    """For each character, the word it belongs to: a character between words belongs to the word
    after it (the last word at the end), so cells liblouis writes for a space reach a word:
    German writes ``3 %`` as one number-and-unit group, the unit's cells from the space before
    it; Portuguese writes `` -- `` as one dash."""
    owner = [-1] * length
    for index, (start, end) in enumerate(spans):
        if end > start:
            owner[start:end] = [index] * (end - start)
    current = next((i for i, (s, e) in reversed(list(enumerate(spans))) if e > s), -1)
    for pos in range(length - 1, -1, -1):
        if owner[pos] >= 0:
            current = owner[pos]
        else:
            owner[pos] = current
    return owner


def _is_unicode_braille(ch: str) -> bool:
    return UNICODE_BRAILLE_BASE <= ord(ch) <= UNICODE_BRAILLE_BASE + 0xFF
