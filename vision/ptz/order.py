"""After the one Tesseract call: a column's continuation put back after its start, and the
pronoun "I" that came out as a bar.

Tesseract's layout analysis sometimes cuts a column in two at something between the columns
(8087_054.3B's caption in small capitals beside its photograph) and then reads the column's
lower part after the next column: every word is found, but a reader hears them out of order.
The words carry their lines and each line its box in the layout, so the fault shows: a block of
lines that begins right under another block, just as wide and at the same place across, but
does not follow it. Such a block is moved to follow it. Nothing else is reordered: where
Tesseract's order holds together (each block follows the one above it, or nothing is right
above it) it is kept, and a block wider or narrower than the one above it (a headline across
columns, a caption) is never taken for its continuation.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import pairwise
from statistics import median

from vision.boxes import Box, Word

MAX_GAP_PITCHES = 1.0  # a continuation starts within a line pitch of the block above
MIN_GAP_PITCHES = -0.5  # line boxes overlap a little (ascenders and descenders)
MIN_OVERLAP = 0.6  # share of the wider block's width the two share across
INDENT_PITCHES = 1.5  # a paragraph's first line is indented by about a line pitch
RUN_GAP_HEIGHTS = 1.5  # word spaces are a third of a line height, column gaps two or more
MIN_BLOCK_LINES = 3  # a line or two out of place (a page number, a stray word) is left
MIN_LINES_BETWEEN = 1  # something else was read between the block and its continuation


@dataclass
class _Line:
    index: int
    items: list[tuple[Word, Box]]
    x0: int
    y0: int
    x1: int
    y1: int


@dataclass
class _Block:
    lines: list[_Line] = field(default_factory=list)

    @property
    def x0(self) -> int:
        return min(ln.x0 for ln in self.lines)

    @property
    def x1(self) -> int:
        return max(ln.x1 for ln in self.lines)

    @property
    def y0(self) -> int:
        return min(ln.y0 for ln in self.lines)

    @property
    def y1(self) -> int:
        return max(ln.y1 for ln in self.lines)


def _lines(words: list[Word], boxes: list[Box]) -> list[_Line]:
    groups: list[tuple[int, list[tuple[Word, Box]]]] = []
    for w, b in zip(words, boxes, strict=True):
        if groups and groups[-1][0] == w.line:
            groups[-1][1].append((w, b))
        else:
            groups.append((w.line, [(w, b)]))
    out = []
    for index, items in groups:
        x0, x1 = _main_run([b for _, b in items])
        y0, y1 = min(b.y for _, b in items), max(b.y2 for _, b in items)
        out.append(_Line(index, items, x0, y0, x1, y1))
    return out


def _main_run(boxes: list[Box]) -> tuple[int, int]:
    """A line's extent across, from its widest run of words: a gap of more than
    RUN_GAP_HEIGHTS line heights is no word space (a speck beside the column that Tesseract
    joined to the line, or the next column)."""
    height = max(1, int(median([b.h for b in boxes])))
    ordered = sorted(boxes, key=lambda b: b.x)
    runs = [[ordered[0]]]
    for b in ordered[1:]:
        if b.x - max(r.x2 for r in runs[-1]) > RUN_GAP_HEIGHTS * height:
            runs.append([b])
        else:
            runs[-1].append(b)
    widest = max(runs, key=lambda r: max(b.x2 for b in r) - min(b.x for b in r))
    return min(b.x for b in widest), max(b.x2 for b in widest)


def _across(a: _Block | _Line, b: _Block | _Line) -> float:
    """How much two blocks share across, as a share of the wider one."""
    shared = min(a.x1, b.x1) - max(a.x0, b.x0)
    return shared / max(1, max(a.x1 - a.x0, b.x1 - b.x0))


def _aligned(a: _Block | _Line, b: _Block | _Line, pitch: float) -> bool:
    """Same left edge (give or take an indent) and mostly the same stretch across."""
    shared = min(a.x1, b.x1) - max(a.x0, b.x0)
    narrower = max(1, min(a.x1 - a.x0, b.x1 - b.x0))
    return abs(a.x0 - b.x0) <= INDENT_PITCHES * pitch and shared > 0.5 * narrower


def _blocks(lines: list[_Line], pitch: float) -> list[_Block]:
    """Tesseract's lines grouped, in its order, into runs that read down one column."""
    blocks: list[_Block] = []
    for ln in lines:
        if blocks:
            last = blocks[-1].lines[-1]
            below = MIN_GAP_PITCHES * pitch <= ln.y0 - last.y1 <= MAX_GAP_PITCHES * pitch
            # A paragraph's last line is short and its first indented: a column's lines share
            # their left edge, near enough.
            if below and _aligned(ln, blocks[-1], pitch):
                blocks[-1].lines.append(ln)
                continue
        blocks.append(_Block([ln]))
    return blocks


def restore_column_order(words: list[Word], boxes: list[Box]) -> tuple[list[Word], list[Box]]:
    """The words (and their layout boxes) with every displaced column continuation moved back
    after the block it continues (what Tesseract read straight on below it goes along); the
    lines are numbered again in the new order."""
    if len(words) != len(boxes) or not words:
        return words, boxes
    lines = _lines(words, boxes)
    pitches = [b.y0 - a.y0 for a, b in pairwise(lines) if b.y0 > a.y0]
    heights = [ln.y1 - ln.y0 for ln in lines]
    pitch = float(median(pitches)) if pitches else float(median(heights)) * 1.5
    pitch = min(pitch, 2.0 * float(median(heights)))  # a jump between columns is not a pitch
    order = _blocks(lines, pitch)
    moved = True
    guard = len(order) ** 2 + 1
    while moved and guard > 0:
        moved = False
        guard -= 1
        for k, blk in enumerate(order):
            if len(blk.lines) < MIN_BLOCK_LINES:
                continue
            for j, above in enumerate(order[: k - 1]):
                if not _follows(blk, above, pitch):
                    continue
                if not _read_elsewhere(order[j + 1 : k], above, blk, pitch):
                    continue
                # Whatever Tesseract read straight on below it goes with it.
                end = k + 1
                while end < len(order) and _straight_below(order[end], order[end - 1], pitch):
                    end += 1
                run = order[k:end]
                del order[k:end]
                order[j + 1 : j + 1] = run
                moved = True
                break
            if moved:
                break
    out_words: list[Word] = []
    out_boxes: list[Box] = []
    for n, ln in enumerate(ln for blk in order for ln in blk.lines):
        for w, b in ln.items:
            out_words.append(Word(w.text, w.box, w.conf, n))
            out_boxes.append(b)
    return out_words, out_boxes


def _follows(blk: _Block, above: _Block, pitch: float) -> bool:
    gap = blk.y0 - above.y1
    within = MIN_GAP_PITCHES * pitch <= gap <= MAX_GAP_PITCHES * pitch
    return within and _aligned(blk, above, pitch) and _across(blk, above) >= MIN_OVERLAP


def _read_elsewhere(between: list[_Block], above: _Block, blk: _Block, pitch: float) -> bool:
    """Whether what Tesseract read between a block and its continuation lies elsewhere: if any
    of it is in this column's stretch, the order there is Tesseract's own small muddle (a
    paragraph's last line read late), not a column read out of turn, and it is left."""
    if sum(len(o.lines) for o in between) < MIN_LINES_BETWEEN:
        return False
    for o in between:
        same_column = _across(o, above) > 0.3 or _aligned(o, above, pitch)
        # ...and in the gap between the two: a stray bit from inside the block above (a line
        # Tesseract split) says nothing about the order below it.
        if same_column and o.y1 > above.y1 - pitch and o.y0 < blk.y0 + pitch:
            return False
    return True


def _straight_below(blk: _Block, above: _Block, pitch: float) -> bool:
    gap = blk.y0 - above.y1
    shared = min(blk.x1, above.x1) - max(blk.x0, above.x0)
    narrower = max(1, min(blk.x1 - blk.x0, above.x1 - above.x0))
    return MIN_GAP_PITCHES * pitch <= gap <= MAX_GAP_PITCHES * pitch and shared > 0.5 * narrower


# The capital I of a serif face, binarized from a view that saw it at a few pixels, loses its
# serifs and comes out as a bar: "One question | asked every official | met".
_BARS = frozenset({"|", "[", "]"})


def mend_capital_i(words: list[Word]) -> list[Word]:
    """A bar standing as a word between two words of the same line, the next one in lower
    case, is the pronoun I (a bar at a line's end, or before a capital, is left alone)."""
    out = list(words)
    for i in range(1, len(words) - 1):
        w, before, after = words[i], words[i - 1], words[i + 1]
        same_line = before.line == w.line == after.line
        if w.text in _BARS and same_line and after.text[:1].islower():
            out[i] = Word("I", w.box, w.conf, w.line)
    return out
