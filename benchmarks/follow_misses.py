"""Where the follower loses words: first words of lines, short lines, or elsewhere.

Runs the simulated finger over pages (the scans and photos in tests/data, or the pages given)
at 120 wpm, scores the follower as ``benchmarks.follow`` does (in-order hits against the words
the simulated reader passed), and classifies every missed word by where it sits on its line:
the line's first word, a word of a short line (at most 3 words), the line's last word, or
elsewhere. Prints one JSON document.

usage: python -m benchmarks.follow_misses [PAGE ...]
"""

from __future__ import annotations

import json
import sys
from collections import Counter
from pathlib import Path

from benchmarks._data import DATA

SHORT_LINE_WORDS = 3


def pages() -> list[Path]:
    ocr = DATA / "ocr"
    return sorted((ocr / "scans").glob("*.tif")) + sorted((ocr / "photos").glob("*.png"))


def misses(page: Path, wpm: float = 120.0) -> dict[str, object]:
    from vision.follow import FollowKind
    from vision.image_io import load_image
    from vision.page_model import build_page_model_isolated
    from vision.synth.evaluate import in_order_matches, run_simulated
    from vision.synth.render import RenderSettings
    from vision.synth.trajectory import TrajectorySettings

    model = build_page_model_isolated(page)
    run = run_simulated(
        load_image(page), model, TrajectorySettings(reading_speed_wpm=wpm), RenderSettings()
    )
    emitted = [e for e in run.events if e.kind is FollowKind.WORD]
    ids = [e.word_id if e.word_id is not None else -1 for e in emitted]  # word 0 is a word
    pairs = in_order_matches(run.word_sequence, ids)
    hit = {run.word_sequence[i] for i, _ in pairs}
    where: Counter[str] = Counter()
    examples: list[str] = []
    for wid in run.word_sequence:
        if wid in hit:
            continue
        line = model.lines[model.line_of_word[wid]]
        pos = line.word_ids.index(wid)
        if len(line.word_ids) <= SHORT_LINE_WORDS:
            kind = "short_line"
        elif pos == 0:
            kind = "first_of_line"
        elif pos == len(line.word_ids) - 1:
            kind = "last_of_line"
        else:
            kind = "inside_line"
        where[kind] += 1
        if len(examples) < 12:
            examples.append(
                f"{kind}: line {line.index + 1} word {pos + 1} {model.words[wid].text!r}"
            )
    lines = model.lines
    return {
        "page": page.name,
        "words": len(run.word_sequence),
        "missed": len(run.word_sequence) - len(hit),
        "missed_by_place": dict(where),
        "lines": len(lines),
        "short_lines": sum(1 for ln in lines if len(ln.word_ids) <= SHORT_LINE_WORDS),
        "examples": examples,
    }


def main(paths: list[Path]) -> dict[str, object]:
    results = [misses(p) for p in paths]
    total: Counter[str] = Counter()
    for r in results:
        total.update(r["missed_by_place"])  # type: ignore[arg-type]
    return {
        "wpm": 120,
        "pages": results,
        "missed_by_place": dict(total),
        "words": sum(int(r["words"]) for r in results),  # type: ignore[call-overload]
        "missed": sum(int(r["missed"]) for r in results),  # type: ignore[call-overload]
    }


if __name__ == "__main__":
    given = [Path(a) for a in sys.argv[1:]]
    print(json.dumps(main(given or pages()), indent=2))
