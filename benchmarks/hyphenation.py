"""Words split across lines, per language: rejoined after OCR, broken for a braille display.

1. **Pages printed with hyphenation**: each language's known text (tests/data/ocr/languages/)
   set in narrow lines, the word that overflows a line hyphenated at its last legal point that
   fits (as a typesetter does), printed through the print-like path and read by Tesseract with
   the language's model. Recall (Unicode-folded ``wordscore``) of the page's own words, before
   and after ``rejoin_lines``, and how many of the line-end hyphens came out as the word.
2. **The real scans** (UNLV, tests/data/ocr/scans/): their ground truth keeps the typesetter's
   33 line-end hyphens; each decision is checked, then the OCR reading is scored against the
   truth with those words whole.
3. **Compounds with their own hyphen** (the tests' list) split at the hyphen: kept or lost.
4. **Breaking for a display**: every word of each page in grade 2 on a 12-cell display: how many
   are wider, broken at legal points or cut.
5. **Dictionaries**: pyphen's patterns against liblouis' ``hyph_*.dic`` (words of 6+ letters with
   a legal point; the scans' real breaks found), and what Tesseract's word lists cost.

Run: `python -m benchmarks.hyphenation [--quick]` (prints one JSON document; --quick skips OCR).
"""

from __future__ import annotations

import contextlib
import itertools
import json
import os
import re
import resource
import sys
import time
from pathlib import Path
from typing import Any

from benchmarks import _wordscore_unicode as ws
from benchmarks import wordscore
from benchmarks._data import DATA

PAGES = DATA / "ocr" / "languages"
SCANS = DATA / "ocr" / "scans"
# Real words split at a line end:
# (language, end of a line, start of the next, the word a reader should get)
SOFT = [
    ("en", "con-", "science", "conscience"),
    ("de", "Brüder-", "lichkeit", "Brüderlichkeit"),
    ("fr", "fra-", "ternité.", "fraternité."),
    ("es", "fraternal-", "mente", "fraternalmente"),
    ("pt", "fraterni-", "dade.", "fraternidade."),
    ("nl", "broeder-", "schap", "broederschap"),
    ("pl", "bezpie-", "czeństwa", "bezpieczeństwa"),
    ("cs", "bezpeč-", "nost.", "bezpečnost."),
    ("da", "broder-", "skabets", "broderskabets"),
    ("no", "menneske-", "rettigheter.", "menneskerettigheter."),
    ("ru", "досто-", "инстве", "достоинстве"),
    ("hi", "स्वतन्-", "त्रता", "स्वतन्त्रता"),
]
HARD = [
    ("en", "mother-in-", "law", "mother-in-law"),
    ("en", "well-", "known", "well-known"),
    ("de", "Baden-", "Württemberg", "Baden-Württemberg"),
    ("de", "E-", "Mail", "E-Mail"),
    ("fr", "grand-", "mère", "grand-mère"),
    ("fr", "peut-", "être", "peut-être"),
    ("pt", "guarda-", "chuva", "guarda-chuva"),
    ("nl", "zwart-", "wit", "zwart-wit"),
    ("pl", "biało-", "czerwony", "biało-czerwony"),
    ("cs", "česko-", "německý", "česko-německý"),
    ("da", "sort-", "hvid", "sort-hvid"),
    ("no", "Sør-", "Afrika", "Sør-Afrika"),
    ("ru", "северо-", "западный", "северо-западный"),
]


CHARS_PER_LINE = 22
DISPLAY_CELLS = 12


def typeset(text: str, language: str, chars: int = CHARS_PER_LINE) -> list[str]:
    """Lines of at most ``chars`` characters, the overflowing word hyphenated where it may be."""
    from app.hyphenation import legal_breaks

    lines: list[str] = []
    line = ""
    for word in text.split():
        while True:
            sep = " " if line else ""
            if len(line) + len(sep) + len(word) <= chars:
                line += sep + word
                break
            room = chars - len(line) - len(sep) - 1
            fits = [i for i in legal_breaks(word, language) if i <= room and word[i - 1] != "-"]
            if fits and line:
                lines.append(line + sep + word[: fits[-1]] + "-")
                word = word[fits[-1] :]
                line = ""
                continue
            if not line:  # a word longer than a line: keep it whole
                line = word
                break
            lines.append(line)
            line = ""
    if line:
        lines.append(line)
    return lines


def _split_words(lines: list[str]) -> list[tuple[str, str, str]]:
    """(end of a line, start of the next, the word whole) for each line-end hyphen."""
    out = []
    for a, b in itertools.pairwise(lines):
        if a.endswith("-") and b.split():
            first, second = a.split()[-1], b.split()[0]
            out.append((first, second, first[:-1] + second))
    return out


def _read(image: Any, lang: str) -> str:
    from vision.ocr import best_engine
    from vision.read_page import read_page

    engine = best_engine(lang=lang)
    try:
        return read_page(image, engine).text
    finally:
        engine.close()


def printed_pages(quick: bool) -> dict[str, object]:
    from app.hyphenation import language_words, rejoin_lines
    from profiles.languages import LANGUAGES
    from vision.synth.text_page import print_page

    out: dict[str, object] = {}
    for code, row in LANGUAGES.items():
        truth = (PAGES / f"{code}.txt").read_text(encoding="utf-8")
        lines = typeset(truth, code)
        splits = _split_words(lines)
        entry: dict[str, object] = {"lines": len(lines), "line_end_hyphens": len(splits)}
        words = language_words(code)
        typeset_rejoined = rejoin_lines(lines, code, words)
        entry["typeset_text_rejoined_recall"] = round(
            ws.recall(truth, "\n".join(typeset_rejoined)), 4
        )
        if not quick:
            got = _read(print_page("\n".join(lines), row.script), row.tesseract)
            rejoined = "\n".join(rejoin_lines(got.splitlines(), code, words))
            whole = [w for _, _, w in splits]
            folded = {w for x in whole for w in wordscore.words(ws.fold(x))}
            entry["recall_as_read"] = round(ws.recall(truth, got), 4)
            entry["recall_rejoined"] = round(ws.recall(truth, rejoined), 4)
            got_words = set(wordscore.words(ws.fold(rejoined)))
            entry["split_words_read_whole"] = f"{len(folded & got_words)}/{len(folded)}"
        out[code] = entry
    return out


def real_scans(quick: bool) -> dict[str, object]:
    from app.hyphenation import join_across_lines, language_words, rejoin_lines
    from vision.image_io import load_image

    words = language_words("en")
    out: dict[str, object] = {}
    decided = {"with_dictionary": 0, "patterns_only": 0, "total": 0}
    for page in ("8071_093.3B", "8087_054.3B"):
        truth = (SCANS / f"{page}.txt").read_text(encoding="utf-8")
        lines = truth.splitlines()
        # every line-end hyphen of these two pages is the typesetter's (all 33 checked by eye)
        whole_truth = re.sub(r"(\S)-\n\s*(\S)", r"\1\2", truth)
        pairs = []
        for a, b in itertools.pairwise(lines):
            m, n = re.search(r"(\S+-)$", a.rstrip()), re.match(r"\s*(\S+)", b)
            if m and n:
                pairs.append((m.group(1), n.group(1)))
        others = [w for ln in lines for w in ln.split()]
        for first, second in pairs:
            right = first[:-1] + second  # all 33 are the typesetter's (checked by eye)
            decided["total"] += 1
            with_words = join_across_lines(first, second, "en", others, words)
            decided["with_dictionary"] += with_words == right
            decided["patterns_only"] += join_across_lines(first, second, "en", others) == right
        entry: dict[str, object] = {"line_end_hyphens": len(pairs)}
        if not quick:
            got = _read(load_image(SCANS / f"{page}.tif"), "eng")
            rejoined = "\n".join(rejoin_lines(got.splitlines(), "en", words))
            entry["recall_vs_truth_with_words_whole"] = {
                "as_read": round(ws.recall(whole_truth, got), 4),
                "rejoined": round(ws.recall(whole_truth, rejoined), 4),
            }
            entry["recall_vs_truth_as_printed"] = {
                "as_read": round(ws.recall(truth, got), 4),
                "rejoined": round(ws.recall(truth, rejoined), 4),
            }
        out[page] = entry
    out["decisions_right"] = decided
    return out


def compounds() -> dict[str, object]:
    from app.hyphenation import join_across_lines, language_words

    result = {}
    for name, cases in (("own_hyphen_kept", HARD), ("typesetters_hyphen_dropped", SOFT)):
        with_dic = sum(
            join_across_lines(a, b, lg, (), language_words(lg)) == w for lg, a, b, w in cases
        )
        patterns = sum(join_across_lines(a, b, lg) == w for lg, a, b, w in cases)
        result[name] = {"cases": len(cases), "with_dictionary": with_dic, "patterns_only": patterns}
    return result


def display_breaks() -> dict[str, object]:
    from app.braille import BrailleTranslator
    from app.hyphenation import layout_cells
    from profiles.languages import LANGUAGES

    out: dict[str, object] = {}
    for code in LANGUAGES:
        text = " ".join((PAGES / f"{code}.txt").read_text(encoding="utf-8").split())
        translation = BrailleTranslator(2, language=code).translate(text)
        wide = [w for w in translation.words if len(w.cells) > DISPLAY_CELLS]
        rows = layout_cells(translation, DISPLAY_CELLS, code)
        hyphenated = sum(1 for r in rows if r.text.endswith("-"))
        longest = max((len(w.cells) for w in translation.words), default=0)
        out[code] = {
            "words": len(translation.words),
            "wider_than_display": len(wide),
            "rows": len(rows),
            "rows_ending_in_a_hyphen": hyphenated,
            "longest_word_cells": longest,
        }
    return out


def dictionaries() -> dict[str, object]:
    import louis

    from app.hyphenation import legal_breaks
    from profiles.languages import LANGUAGES

    liblouis_dic = {"en": "hyph_en_US.dic", "de": "hyph_de_DE.dic", "fr": "hyph_fr_FR.dic",
                    "es": "hyph_es_ES.dic", "pt": "hyph_pt_PT.dic", "nl": "hyph_nl_NL.dic",
                    "pl": "hyph_pl_PL.dic", "cs": "hyph_cs_CZ.dic", "da": "hyph_da_DK.dic",
                    "no": "hyph_nb_NO.dic", "ru": "hyph_ru.dic"}  # fmt: skip
    coverage: dict[str, object] = {}
    for code, row in LANGUAGES.items():
        text = (PAGES / f"{code}.txt").read_text(encoding="utf-8")
        long_words = sorted({w for w in re.findall(r"\w+", text) if len(w) >= 6 and w.isalpha()})
        py = sum(1 for w in long_words if legal_breaks(w, code))
        ll = 0
        if code in liblouis_dic:
            table = f"{row.table_for(1)},{liblouis_dic[code]}"
            for w in long_words:
                with contextlib.suppress(RuntimeError):
                    ll += "1" in louis.hyphenate([table], w)
        coverage[code] = {"words_6_plus": len(long_words), "pyphen": py, "liblouis": ll}
    return coverage


def wordlist_cost() -> dict[str, object]:
    import tempfile

    from profiles.languages import LANGUAGES
    from vision.ocr.wordlist import _load, wordlist_path

    out: dict[str, object] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for row in LANGUAGES.values():
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            path = wordlist_path(row.tesseract, Path(tmp))
            unpack_s = time.perf_counter() - t0
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            if path is None:
                out[row.code] = None
                continue
            c0 = time.process_time()
            words = _load(path)
            out[row.code] = {
                "words": len(words),
                "file_kb": path.stat().st_size // 1024,
                "unpack_cpu_s": round(
                    after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime, 2
                ),
                "unpack_wall_s": round(unpack_s, 2),
                "load_cpu_s": round(time.process_time() - c0, 2),
            }
    return out


def main(quick: bool = False) -> dict[str, object]:
    loadavg = Path("/proc/loadavg")
    load = loadavg.read_text().split()[:3] if loadavg.exists() else []
    started = time.strftime("%Y-%m-%d %H:%M", time.gmtime())
    doc: dict[str, object] = {
        "printed_pages": printed_pages(quick),
        "real_scans": real_scans(quick),
        "compounds": compounds(),
        "display_12_cells_grade_2": display_breaks(),
        "dictionary_coverage": dictionaries(),
        "tesseract_wordlists": wordlist_cost(),
        "max_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
        "started_utc": started,
        "loadavg_start": load,
        "loadavg_end": loadavg.read_text().split()[:3] if loadavg.exists() else [],
    }
    return doc


if __name__ == "__main__":
    os.environ.setdefault("OMP_THREAD_LIMIT", "1")
    print(json.dumps(main("--quick" in sys.argv[1:]), ensure_ascii=False, indent=1))
