"""Two engines' readings of the same print, merged word by word.

Tesseract and RapidOCR fail differently (Tesseract on small and photographed print, RapidOCR on
broken strokes and run-together words), so a word both read alike is very likely on the page,
and a word they read differently, neither of them surely, is likely wrong. A blind reader cannot
tell a misreading from print, and precision counts every emitted word not on the page, so such a
word is dropped rather than spoken (docs/ocr.md, measured).
"""

from __future__ import annotations

import difflib
from dataclasses import replace

from vision.boxes import Word

# A line holding one word this unsure is worth a second reading, even when sure on average.
UNSURE_WORD_CONF = 80.0
# A word the engines disagree on is kept only when the engine that read it is this sure.
DISPUTED_MIN_CONF = 90.0
# A word only one engine read (the other read nothing there) is kept when this sure.
UNMATCHED_MIN_CONF = 80.0
# Where they differ, the second engine's reading replaces the first's only when surer by this
# (5 changed nothing on the PTZ layouts, 10 cost an order flip: docs/ocr.md).
SECOND_MARGIN = 0.0
AGREED_CONF = 99.0  # both engines read it alike

_FOLD = str.maketrans(
    {"\u2018": "'", "\u2019": "'", "\u201c": '"', "\u201d": '"', "\u2013": "-", "\u2014": "-"}
)
_EDGE = ".,;:!?\"'()[]{}*_"


def same_word(a: str, b: str) -> bool:
    """Whether two readings are the same word (case, quotes and edge punctuation aside)."""
    return _key(a) == _key(b) and bool(_key(a))


def _key(text: str) -> str:
    return text.translate(_FOLD).strip(_EDGE).lower()


def line_is_unsure(words: list[Word], below_conf: float) -> bool:
    """Whether a line is worth a second engine's reading: unsure on average, or of a word."""
    if not words:
        return False
    mean = sum(w.conf for w in words) / len(words)
    return mean < below_conf or min(w.conf for w in words) < UNSURE_WORD_CONF


def vote_line(first: list[Word], second: list[Word]) -> list[Word]:
    """One line read by two engines, merged word by word (``first``'s boxes where both read).

    Words both read alike are kept (sure); where they differ, the surer engine's words are kept
    if it is surer than DISPUTED_MIN_CONF, else dropped; words one engine read where the other
    read nothing are kept when surer than UNMATCHED_MIN_CONF.
    """
    if not first and not second:
        return []
    a = [_key(w.text) for w in first]
    b = [_key(w.text) for w in second]
    out: list[Word] = []
    matcher = difflib.SequenceMatcher(a=a, b=b, autojunk=False)
    for op, i1, i2, j1, j2 in matcher.get_opcodes():
        ours, theirs = first[i1:i2], second[j1:j2]
        if op == "equal":
            out.extend(
                replace(w, text=_better_spelling(w, o), conf=max(AGREED_CONF, w.conf, o.conf))
                for w, o in zip(ours, theirs, strict=True)
            )
        elif op == "replace":
            pick = theirs if _mean_conf(theirs) > _mean_conf(ours) + SECOND_MARGIN else ours
            out.extend(w for w in pick if w.conf >= DISPUTED_MIN_CONF)
        else:  # one engine read words where the other read none
            out.extend(w for w in ours or theirs if w.conf >= UNMATCHED_MIN_CONF)
    line = (first or second)[0].line
    return [replace(w, line=line) for w in sorted(out, key=lambda w: w.box.x)]


def vote_word(first: Word, second_text: str, second_conf: float) -> Word | None:
    """One word read by two engines: kept when they agree or when ``first`` is sure; None when
    they disagree and ``first`` is unsure (better a gap than a wrong word)."""
    if same_word(first.text, second_text):
        return replace(first, conf=max(AGREED_CONF, first.conf, second_conf))
    if first.conf >= DISPUTED_MIN_CONF:
        return first
    if second_conf >= DISPUTED_MIN_CONF and second_text and " " not in second_text.strip():
        return replace(first, text=second_text.strip(), conf=second_conf)
    return None


def _better_spelling(first: Word, second: Word) -> str:
    # the same word; keep the surer engine's case and punctuation
    return first.text if first.conf >= second.conf else second.text


def _mean_conf(words: list[Word]) -> float:
    return sum(w.conf for w in words) / len(words) if words else -1.0
