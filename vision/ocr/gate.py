"""The plausibility gate: words and lines that are not print are dropped, not read aloud.

A blind reader cannot tell syllables read off wood grain, a picture or a paper edge from print,
so a doubtful line is worse than a gap. Each word must be read surely enough and look like
print (letters, digits and the punctuation print uses); each line must be mostly such words.
The thresholds are measured on the shared pages (docs/ocr.md, precision).
"""

from __future__ import annotations

import itertools
import re
import unicodedata

import numpy as np

from vision.boxes import Box, Word

MIN_WORD_CONF = 50.0
MIN_LINE_CONF = 65.0
MIN_PLAUSIBLE_SHARE = 0.6  # of a line's words
SHORT_LINE_CONF = 80.0  # a line of one or two short words must be read this surely

# Latin letters (RapidOCR is offered for Latin-script languages only, vision/ocr/select.py); a
# Chinese character (its model's other script) is not a word here.
_LATIN = "A-Za-zÀ-ÖØ-öø-ɏḀ-ỿ"
# Print: words, numbers, prices, dates, codes; with the punctuation around and inside them.
_CORE = re.compile(
    r"^(?:[$£€]?[0-9]+(?:[.,:/%-][0-9]+)*"  # numbers, prices, dates, times
    # words (Latin letters with any accent: "może", "čtvrt"), hyphenated, abbreviations
    rf"|[{_LATIN}]+(?:['’.&—–\u2010\u2011\u00ad-][{_LATIN}]+)*"
    r"|[A-Za-z0-9]+(?:[-/.][A-Za-z0-9]+)*"  # codes: C02F4216EBD61653, A-4, 1/2
    r")$"
)
_LEAD = "\"'([“‘«¿¡"
_TRAIL = "\"')].,;:!?*#%”’»-"
_SIGNS = set("#&=+%$/-@*§©®™")  # a sign standing alone that print uses
_VOWELS = set("aeiouyæøœ")  # with their accents: é, ą, ů, ý ...


def _is_vowel(ch: str) -> bool:
    return unicodedata.normalize("NFD", ch.lower())[0] in _VOWELS


def looks_like_print(text: str) -> bool:
    """Whether a word's characters are those of print (not "_—", ",.'", "iI|l")."""
    if not text:
        return False
    if all(ch in _SIGNS or ch in ":." for ch in text):
        return any(ch in _SIGNS for ch in text) and len(text) <= 2  # "#", "=", "#:"
    core = text.lstrip(_LEAD).rstrip(_TRAIL)
    if not core or not _CORE.match(core):
        return False
    letters = [ch for ch in core if ch.isalpha()]
    if len(letters) >= 5 and not any(_is_vowel(ch) for ch in letters) and not core.isupper():
        return False  # "rnnstk": a long run of consonants is texture read as letters
    # "aBcDe" (each part of "Greco-Roman" on its own)
    return all(
        _case_flips([ch for ch in part if ch.isalpha()]) < 4 for part in re.split(r"\W", core)
    )


def _case_flips(letters: list[str]) -> int:
    return sum(1 for a, b in itertools.pairwise(letters) if a.isupper() != b.isupper())


def plausible_word(word: Word) -> bool:
    return word.conf >= MIN_WORD_CONF and looks_like_print(word.text)


def plausible_line(words: list[Word]) -> bool:
    """A line of print: surely read on average and mostly made of print-like words."""
    if not words:
        return False
    conf = float(np.mean([w.conf for w in words]))
    if conf < MIN_LINE_CONF:
        return False
    share = sum(plausible_word(w) for w in words) / len(words)
    if share < MIN_PLAUSIBLE_SHARE:
        return False
    chars = sum(ch.isalnum() for w in words for ch in w.text)
    return not (chars <= 3 and conf < SHORT_LINE_CONF)


# Print run together by the recogniser (it drops the space after a full stop, and between a
# small word and a capitalised one): "mode.To", "ofWhite". Two lower-case letters at least
# before the cut, so "McDonald", "iPhone", "U.S." and "e.g." stay whole.
_RUN_TOGETHER = re.compile(r"(?<=[a-z]{2}[.,;:!?])(?=[A-Z][a-z])|(?<=[a-z]{2})(?=[A-Z][a-z]{2})")


def split_run_together(words: list[Word]) -> list[Word]:
    """Words the recogniser ran together, split, each with its share of the box."""
    out: list[Word] = []
    for w in words:
        parts = [p for p in _RUN_TOGETHER.split(w.text) if p]
        if len(parts) == 1:
            out.append(w)
            continue
        px_per_char = w.box.w / max(len(w.text), 1)
        x = float(w.box.x)
        for part in parts:
            width = max(1, round(len(part) * px_per_char))
            out.append(Word(part, Box(round(x), w.box.y, width, w.box.h), w.conf, w.line))
            x += len(part) * px_per_char
    return out


def gate_lines(words: list[Word]) -> list[Word]:
    """Words of the plausible lines that are themselves plausible, order kept (words run
    together are split first)."""
    words = split_run_together(words)
    lines: dict[int, list[Word]] = {}
    for w in words:
        lines.setdefault(w.line, []).append(w)
    keep = {n for n, members in lines.items() if plausible_line(members)}
    return [w for w in words if w.line in keep and plausible_word(w)]
