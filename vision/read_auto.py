"""Reading a page with RapidOCR, alone or beside Tesseract (the `auto` engine).

Three cases, decided from the page itself (measured in docs/ocr.md):

- small or low-resolution print (Tesseract would enlarge it): RapidOCR reads the page, lines put
  in Tesseract's layout order (its layout analysis alone, without recognition, is cheap);
- a photographed page whose lines curl (read line by line along fitted curves): both engines
  read each straightened line and the surer reading is kept;
- clean print at scan resolution: Tesseract reads it, RapidOCR re-reads the lines Tesseract was
  unsure of.
"""

from __future__ import annotations

import logging

import numpy as np

from vision.boxes import Box, Word
from vision.ocr.base import OcrEngine, PageSegMode
from vision.ocr.gate import gate_lines
from vision.ocr.vote import line_is_unsure, vote_line

log = logging.getLogger(__name__)

UNSURE_LINE_CONF = 80.0  # Tesseract's mean word confidence below which RapidOCR re-reads a line
RAPID_OVER_TESS_MARGIN = 5.0
LINE_PAD_FRAC = 0.25  # of the line height, around a line crop


def read_with_rapid(
    image: np.ndarray,
    rapid: OcrEngine,
    layout: OcrEngine | None,
    layout_image: np.ndarray,
    layout_scale: float = 1.0,
) -> list[Word]:
    """RapidOCR's lines over the whole page, in the layout engine's reading order.

    ``layout_image`` is the page as the layout engine reads best (small print enlarged by
    ``layout_scale``); its blocks are scaled back to the page."""
    result = rapid.recognize(image, PageSegMode.AUTO)
    lines: dict[int, list[Word]] = {}
    for w in result.words:
        lines.setdefault(w.line, []).append(w)
    blocks: list[Box] = []
    if layout is not None:
        try:
            blocks = [b.scaled(1 / layout_scale) for b in layout.layout_blocks(layout_image)]
        except Exception as exc:  # order falls back to top-to-bottom
            log.warning("layout analysis failed (%s); lines read top to bottom", exc)
    ordered = order_lines(list(lines.values()), blocks)
    return gate_lines(renumber(ordered))


def order_lines(lines: list[list[Word]], blocks: list[Box]) -> list[list[Word]]:
    """Lines grouped by the block that holds them (blocks in reading order), each block's lines
    in column order (a block Tesseract drew over two columns is split, see column_order)."""
    if not blocks:
        return column_order(lines)
    groups: dict[int, list[list[Word]]] = {}
    for line in lines:
        box = _line_box(line)
        best, best_overlap = -1, 0.0
        for i, b in enumerate(blocks):
            o = _overlap(box, b) / max(box.area, 1)
            if o > best_overlap:
                best, best_overlap = i, o
        if best < 0 or best_overlap < 0.2:
            # outside every block (Tesseract missed it): with the block nearest its centre
            best = int(np.argmin([(b.cx - box.cx) ** 2 + (b.cy - box.cy) ** 2 for b in blocks]))
        groups.setdefault(best, []).append(line)
    return [line for i in sorted(groups) for line in column_order(groups[i])]


SPANNING_FRAC = 0.7  # a line this wide (of its region) spans the columns: a heading


def column_order(lines: list[list[Word]]) -> list[list[Word]]:
    """Reading order of lines by recursive cuts: columns left to right where a vertical gap
    runs through the region, top to bottom around lines that span it (headings)."""
    if len(lines) <= 1:
        return list(lines)
    boxes = [_line_box(ln) for ln in lines]
    # a vertical gap no line crosses: split into columns
    order = sorted(range(len(lines)), key=lambda i: boxes[i].x)
    reach = boxes[order[0]].x2
    for k in range(1, len(order)):
        i = order[k]
        if boxes[i].x > reach:
            left = [lines[j] for j in order[:k]]
            right = [lines[j] for j in order[k:]]
            return column_order(left) + column_order(right)
        reach = max(reach, boxes[i].x2)
    # lines spanning the region cut it into bands read top to bottom
    x0 = min(b.x for b in boxes)
    width = max(b.x2 for b in boxes) - x0
    by_y = sorted(range(len(lines)), key=lambda i: boxes[i].cy)
    spanning = [i for i in by_y if boxes[i].w >= SPANNING_FRAC * width]
    if not spanning or len(spanning) == len(lines):
        return [lines[i] for i in by_y]
    out: list[list[Word]] = []
    band: list[list[Word]] = []
    for i in by_y:
        if i in spanning:
            out.extend(column_order(band))
            band = []
            out.append(lines[i])
        else:
            band.append(lines[i])
    out.extend(column_order(band))
    return out


def reread_unsure_lines(
    gray: np.ndarray, words: list[Word], rapid: OcrEngine, below_conf: float = UNSURE_LINE_CONF
) -> list[Word]:
    """Tesseract's lines it was unsure of, read again by RapidOCR; the two readings merged
    word by word (vision/ocr/vote.py)."""
    lines: dict[int, list[Word]] = {}
    for w in words:
        lines.setdefault(w.line, []).append(w)
    out: list[Word] = []
    failed = False
    for line_no, members in lines.items():
        if not line_is_unsure(members, below_conf):
            out.extend(members)
            continue
        box = _line_box(members)
        pad = max(2, round(box.h * LINE_PAD_FRAC))
        x0, y0 = max(0, box.x - pad), max(0, box.y - pad)
        crop = gray[y0 : box.y2 + pad, x0 : box.x2 + pad]
        if crop.size == 0:
            out.extend(members)
            continue
        if failed:
            out.extend(members)
            continue
        try:
            result = rapid.recognize(crop, PageSegMode.SINGLE_LINE)
        except Exception as exc:  # keep Tesseract's reading of this line and the rest
            log.warning("RapidOCR failed on a line (%s); Tesseract's reading kept", exc)
            failed = True
            out.extend(members)
            continue
        # the crop's box is the padded line; put the words back on the line itself
        second = [
            Word(w.text, Box(max(box.x, x0 + w.box.x), box.y, w.box.w, box.h), w.conf, line_no)
            for w in result.words
        ]
        out.extend(vote_line(members, second))  # word by word (vision/ocr/vote.py)
    return out


UNSURE_WORD_CONF = 70.0


def reread_words_with(
    image: np.ndarray, words: list[Word], second: OcrEngine, below_conf: float = UNSURE_WORD_CONF
) -> list[Word]:
    """Each word read unsurely, read again alone by a second engine (recognition only);
    its reading is kept when it is one word and surer by a margin."""
    out = []
    failed = False
    for w in words:
        if w.conf >= below_conf:
            out.append(w)
            continue
        b = w.box
        pad = max(2, round(b.h * LINE_PAD_FRAC))
        crop = image[max(0, b.y - pad) : b.y2 + pad, max(0, b.x - pad) : b.x2 + pad]
        if crop.size == 0:
            out.append(w)
            continue
        if failed:
            out.append(w)
            continue
        try:
            result = second.recognize(crop, PageSegMode.SINGLE_WORD)
        except Exception as exc:  # keep the first engine's reading of this word and the rest
            log.warning("%s failed on a word (%s); the first reading kept", second.name, exc)
            failed = True
            out.append(w)
            continue
        text = " ".join(x.text for x in result.words)
        if text and " " not in text and result.mean_conf >= w.conf + RAPID_OVER_TESS_MARGIN:
            out.append(Word(text, w.box, result.mean_conf, w.line))
        else:
            out.append(w)
    return out


def renumber(lines: list[list[Word]]) -> list[Word]:
    out = []
    for n, line in enumerate(ln for ln in lines if ln):
        for w in sorted(line, key=lambda w: w.box.x):
            out.append(Word(w.text, w.box, w.conf, n))
    return out


def _line_box(line: list[Word]) -> Box:
    box = line[0].box
    for w in line[1:]:
        box = box.union(w.box)
    return box


def _overlap(a: Box, b: Box) -> float:
    w = min(a.x2, b.x2) - max(a.x, b.x)
    h = min(a.y2, b.y2) - max(a.y, b.y)
    return float(max(0, w) * max(0, h))
