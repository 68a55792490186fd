"""The team's word scorer with Unicode-aware folding, for pages in any language and script.

``benchmarks/wordscore.py`` stays a verbatim copy; this wrapper folds both texts first:
Unicode NFC (Tesseract and a truth file may compose "é" differently), case folding beyond
``lower()`` (ß, final sigma), typographic quotes of other languages (« » „ ‚ ‹ ›) and the
Devanagari danda (।, ॥) as punctuation. ``accents=False`` also drops diacritics, reported apart
(never the headline figure: "pecheur" for "pêcheur" is a misreading a reader hears).
Underscored so that `python -m benchmarks` does not run it as a benchmark.

usage: python -m benchmarks._wordscore_unicode TRUTH OCR_TEXT [--no-accents]
"""

from __future__ import annotations

import json
import sys
import unicodedata
from pathlib import Path

from benchmarks import wordscore

_QUOTES = str.maketrans(
    {"«": '"', "»": '"', "„": '"', "‚": "'", "‹": "'", "›": "'", "।": " ", "॥": " ", "\u00a0": " "}
)


def fold(text: str, accents: bool = True) -> str:
    """Text normalised for scoring: NFC, case-folded, other languages' quotes as ASCII."""
    text = unicodedata.normalize("NFC", text).translate(_QUOTES).casefold()
    if not accents:
        decomposed = unicodedata.normalize("NFD", text)
        text = "".join(c for c in decomposed if not unicodedata.combining(c))
    return unicodedata.normalize("NFC", text)


def recall(truth: str, got: str, accents: bool = True) -> float:
    return wordscore.recall(fold(truth, accents), fold(got, accents))


def accuracy(truth: str, got: str, accents: bool = True) -> float:
    return wordscore.accuracy(fold(truth, accents), fold(got, accents))


def main(argv: list[str]) -> int:
    args = [a for a in argv if a != "--no-accents"]
    if len(args) != 2:
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    truth = wordscore.read_truth(args[0])
    got = Path(args[1]).read_text(encoding="utf-8", errors="replace")
    accents = "--no-accents" not in argv
    print(
        json.dumps(
            {"recall": recall(truth, got, accents), "accuracy": accuracy(truth, got, accents)}
        )
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
