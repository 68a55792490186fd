"""Reading a whole page image: preprocessing, word boxes, Tesseract, words in reading order."""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import cv2
import numpy as np

from vision.boxes import Box, Word, text_of
from vision.errors import BadImage, MissingOcrEngine
from vision.image_io import to_gray
from vision.memory import trim_heap
from vision.ocr.base import OcrEngine, PageSegMode
from vision.ocr.vote import vote_line
from vision.preprocess import (
    PreprocessSettings,
    binarize,
    clean_binary,
    estimate_text_height,
    word_boxes,
)
from vision.text_lines import TextLine, chain_lines, line_order, page_is_warped, straighten

log = logging.getLogger(__name__)

# Tesseract reads best with letters about 20-40 px tall; smaller print is enlarged first.
MIN_TEXT_HEIGHT_PX = 18.0
MAX_UPSCALE = 3.0
# ...but not past this size: enlarging a 12 MP photo of small print 3 times would make a
# 108 MP page (each enlarged megapixel costs about 7 MB while it is thresholded and read).
MAX_ENLARGED_PIXELS = 16_000_000


def ocr_scale(text_height_px: float, pixels: int) -> float:
    """How much to enlarge a page for Tesseract: small print up to 18 px, within the caps."""
    if text_height_px >= MIN_TEXT_HEIGHT_PX:
        return 1.0
    scale = min(MAX_UPSCALE, MIN_TEXT_HEIGHT_PX / max(text_height_px, 1.0))
    cap = (MAX_ENLARGED_PIXELS / max(pixels, 1)) ** 0.5
    return max(1.0, min(scale, cap))


@dataclass
class PageReading:
    words: list[Word]
    word_boxes: list[Box]
    text_height_px: float
    timings_ms: dict[str, float] = field(default_factory=dict)
    straightened: bool = False  # read line by line along fitted curves (a curled photo)
    path: str = "tesseract"  # how it was read: tesseract, rapidocr, or auto's choice

    @property
    def text(self) -> str:
        return text_of(self.words)


def read_page(
    image: np.ndarray,
    engine: OcrEngine,
    settings: PreprocessSettings | None = None,
) -> PageReading:
    """Read every word of a page image (a scan or a photo) in reading order."""
    if image is None or image.size == 0 or min(image.shape[:2]) < 8:
        raise BadImage("the image is empty or too small to hold text")
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    gray = to_gray(image)
    ink = clean_binary(binarize(gray, settings))
    text_h = estimate_text_height(ink)
    boxes = word_boxes(ink, text_h)
    if not boxes:
        # a blank page: nothing to enlarge or read (a 12 MP blank photo was enlarged to 39 MP)
        timings["preprocess"] = (time.perf_counter() - t0) * 1000
        return PageReading([], [], text_h, timings)
    scale = ocr_scale(text_h, gray.shape[0] * gray.shape[1])
    lines = chain_lines(boxes, text_h)
    warped = page_is_warped(lines)
    trim_heap()  # the threshold's and component maps' freed pages, before OCR's peak
    t1 = time.perf_counter()
    timings["preprocess"] = (t1 - t0) * 1000

    def ink_for_ocr() -> np.ndarray:
        # the page as Tesseract reads it, small print enlarged; only made where it is read
        if scale <= 1.01:
            return ink
        big = cv2.resize(gray, None, fx=scale, fy=scale, interpolation=cv2.INTER_CUBIC)
        return clean_binary(binarize(big, settings))

    tess, rapid = engines_of(engine)
    if rapid is not None:
        words, path = _read_with_rapid(
            image, gray, ink, ink_for_ocr, scale, lines, warped, text_h, tess, rapid
        )
        trim_heap()
        timings["ocr"] = (time.perf_counter() - t1) * 1000
        return PageReading(words, boxes, text_h, timings, warped, path)
    assert tess is not None
    engine = tess
    if warped:
        # A photographed page whose lines tilt or curl: straighten and read line by line.
        words = read_straightened_lines(gray, lines, engine, text_h)
    else:
        result = engine.recognize(255 - ink_for_ocr(), PageSegMode.AUTO)
        trim_heap()
        words = [w for w in result.words if _is_text(w)]
        if scale > 1.01:
            words = [Word(w.text, w.box.scaled(1 / scale), w.conf, w.line) for w in words]
        t2 = time.perf_counter()
        timings["ocr"] = (t2 - t1) * 1000
        words = reread_unsure_words(gray, words, engine)
        timings["reread"] = (time.perf_counter() - t2) * 1000
        return PageReading(words, boxes, text_h, timings, warped)
    timings["ocr"] = (time.perf_counter() - t1) * 1000
    return PageReading(words, boxes, text_h, timings, warped)


def read_page_with_fallback(
    image: np.ndarray, engine: OcrEngine, settings: PreprocessSettings | None = None
) -> tuple[PageReading, str]:
    """read_page, and if the engine fails on the page, the other engine (one logged line).

    The other engine reads the same languages (``engine.lang``): a French page stays French.
    Returns the reading and the name of the engine(s) that produced it."""
    try:
        return read_page(image, engine, settings), getattr(engine, "parts", engine.name)
    except BadImage:
        raise
    except Exception as exc:  # an engine's own failure (onnxruntime, tesseract) on this page
        other, opened = _other_engine(engine)
        if other is None:
            raise MissingOcrEngine(f"OCR engine {engine.name} failed on the page: {exc}") from exc
        log.warning(
            "OCR engine %s failed on the page (%s); reading it with %s",
            getattr(engine, "parts", engine.name),
            exc,
            other.name,
        )
        try:
            return read_page(image, other, settings), other.name
        finally:
            if opened:
                other.close()


def _other_engine(engine: OcrEngine) -> tuple[OcrEngine | None, bool]:
    """The engine to try when ``engine`` fails, reading its languages, and whether it was opened
    here (to be closed): auto's Tesseract, else RapidOCR (English only) or the other way of
    running Tesseract."""
    from vision.ocr.auto import AutoEngine
    from vision.ocr.select import TESSERACT_PRIORITY, RapidOcrEngine, open_engine

    lang = engine.lang
    if isinstance(engine, AutoEngine):
        if engine.tesseract is not None and engine.rapid is not None:
            return engine.tesseract, False
        if engine.tesseract is None:
            return None, False
        engine = engine.tesseract
        lang = engine.lang
    if engine.name == "rapidocr":
        return open_engine(TESSERACT_PRIORITY, lang), True
    others = tuple(c for c in TESSERACT_PRIORITY if c.name != engine.name)
    return open_engine((RapidOcrEngine, *others), lang), True


def engines_of(engine: OcrEngine) -> tuple[OcrEngine | None, OcrEngine | None]:
    """(Tesseract, RapidOCR) behind an engine: auto holds both, the others one."""
    from vision.ocr.auto import AutoEngine

    if isinstance(engine, AutoEngine):
        return engine.tesseract, engine.rapid
    if engine.name == "rapidocr":
        return None, engine
    return engine, None


def _read_with_rapid(
    image: np.ndarray,
    gray: np.ndarray,
    ink: np.ndarray,
    ink_for_ocr: Callable[[], np.ndarray],
    scale: float,
    lines: list[TextLine],
    warped: bool,
    text_h: float,
    tess: OcrEngine | None,
    rapid: OcrEngine,
) -> tuple[list[Word], str]:
    """The page read by RapidOCR alone or by auto (see vision.read_auto)."""
    from vision.ocr.gate import gate_lines
    from vision.read_auto import read_with_rapid, reread_unsure_lines

    if tess is None:
        return read_with_rapid(image, rapid, None, 255 - ink), "rapidocr"
    if warped:
        words = read_straightened_lines(gray, lines, tess, text_h, second=rapid)
        return gate_lines(words), "auto:lines"
    if scale > 1.01:
        # layout on the page as it is: measured better than on the enlarged page (docs/ocr.md)
        return read_with_rapid(image, rapid, tess, 255 - ink), "auto:rapidocr"
    result = tess.recognize(255 - ink_for_ocr(), PageSegMode.AUTO)
    words = [w for w in result.words if _is_text(w)]
    words = reread_unsure_lines(gray, words, rapid)
    return gate_lines(reread_unsure_words(gray, words, tess)), "auto:tesseract"


UNSURE_CONF = 70.0
REREAD_SCALE = 2.0
REREAD_GAIN = 10.0


def reread_unsure_words(
    gray: np.ndarray, words: list[Word], engine: OcrEngine, below_conf: float = UNSURE_CONF
) -> list[Word]:
    """Read each word Tesseract was unsure of again, alone and enlarged (the paper's idea of a
    high-resolution second look); keep the new reading only if it is clearly surer."""
    out = []
    for w in words:
        if w.conf >= below_conf:
            out.append(w)
            continue
        b = w.box
        pad = max(2, round(b.h * 0.4))
        crop = gray[max(0, b.y - pad) : b.y2 + pad, max(0, b.x - pad) : b.x2 + pad]
        if crop.size == 0:
            out.append(w)
            continue
        big = cv2.resize(
            crop, None, fx=REREAD_SCALE, fy=REREAD_SCALE, interpolation=cv2.INTER_CUBIC
        )
        text, conf = engine.recognize_text(big, PageSegMode.SINGLE_WORD)
        text = text.strip()
        if text and " " not in text and conf >= w.conf + REREAD_GAIN:
            out.append(Word(text, w.box, conf, w.line))
        else:
            out.append(w)
    return out


LINE_HEIGHT_FOR_OCR_PX = 32.0
MIN_LINE_CONF = 60.0
MIN_LINE_CHARS = 3
LONE_NUMBER_CONF = 80.0
STRAIGHTEN_PAD = 0.5  # strip height above and below the line, in line heights


def read_straightened_lines(
    gray: np.ndarray,
    lines: list[TextLine],
    engine: OcrEngine,
    text_height_px: float = 0.0,
    second: OcrEngine | None = None,
) -> list[Word]:
    """OCR each text line straightened along its fitted curve; boxes mapped back to the page.

    With a ``second`` engine each line is read by both and the surer reading is kept."""
    words: list[Word] = []
    line_no = 0
    for line in line_order(lines):
        strip = straighten(gray, line, STRAIGHTEN_PAD)
        factor = LINE_HEIGHT_FOR_OCR_PX / max(line.height_px, 1.0)
        strip = cv2.resize(strip, None, fx=factor, fy=factor, interpolation=cv2.INTER_CUBIC)
        result = engine.recognize(strip, PageSegMode.SINGLE_LINE)
        found = [w for w in result.words if any(ch.isalnum() for ch in w.text)]
        if second is not None:
            other = second.recognize(strip, PageSegMode.SINGLE_LINE)
            other_found = [w for w in other.words if any(ch.isalnum() for ch in w.text)]
            short = sum(ch.isalnum() for w in other_found for ch in w.text) < MIN_LINE_CHARS
            agree = [w.text for w in found] == [w.text for w in other_found]
            # RapidOCR reads a picture's edge in a strip as a sure "1" or "4": a line of one
            # or two characters counts only when both engines read it alike
            if not (short and not agree):
                found = vote_line(found, other_found)  # word by word (vision/ocr/vote.py)
        # A "line" chained through a picture reads as a string of unsure fragments: a whole
        # line that Tesseract is unsure of is left out rather than read to the user as noise.
        if not found or float(np.mean([w.conf for w in found])) < MIN_LINE_CONF:
            continue
        # Single-line mode always reads *something*: a "line" chained over wood grain, a paper
        # edge or a fold reads as one or two characters. Page layout analysis used to reject
        # these; here a line must read as at least three letters or digits to count.
        # A number standing alone (a page or section number) is kept when it is read surely
        # and printed at least as large as the page's text.
        if sum(ch.isalnum() for w in found for ch in w.text) < MIN_LINE_CHARS and not (
            _is_lone_number(found, text_height_px * factor)
        ):
            continue
        for w in found:
            words.append(Word(w.text, strip_box_to_page(w.box, line, factor), w.conf, line_no))
        line_no += 1
    return words


def strip_box_to_page(box: Box, line: TextLine, factor: float) -> Box:
    """A word's box in the (enlarged) straightened strip, mapped back to the page.

    The strip is the page shifted column by column so that the line's centre curve runs
    level (``straighten``), so its box's top and bottom edges are followed back along the
    curve across the word's width; the page box is their bounding box. A tilted word's box is
    therefore as tall as the print it covers, and it sits where the word does, not where the
    line's centre is.
    """
    margin = round(line.height_px * 0.5)  # as straighten() widens the strip
    x_origin = max(0, line.x0 - margin)
    strip_half_h = round(line.height_px * (1 + 2 * STRAIGHTEN_PAD)) / 2
    x_left = x_origin + box.x / factor
    x_right = x_origin + box.x2 / factor
    xs = np.linspace(x_left, x_right, 5)
    centre = line.y_at(np.clip(xs, line.x0, line.x1))
    top = float(np.min(centre)) + box.y / factor - strip_half_h
    bottom = float(np.max(centre)) + box.y2 / factor - strip_half_h
    x = round(x_left)
    y = round(top)
    return Box(x, y, max(1, round(x_right) - x), max(1, round(bottom) - y))


def _is_lone_number(found: list[Word], min_height_px: float) -> bool:
    """One surely read number, as tall as the text (heights in the enlarged strip)."""
    return (
        len(found) == 1
        and found[0].text.strip(".,:;()").isdigit()
        and found[0].conf >= LONE_NUMBER_CONF
        and found[0].box.h >= 0.8 * min_height_px
    )


def _is_text(word: Word) -> bool:
    # Tesseract reads picture fragments as strings of punctuation with low confidence.
    has_alnum = any(ch.isalnum() for ch in word.text)
    return has_alnum or word.conf >= 60
