"""Run time of the PTZ rapid-OCR method: word boxes on the zoom-0 image, each word cut from the
first zoomed view that holds it whole, binarized, laid out in one large image, one Tesseract call.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import cv2
import numpy as np

from vision.boxes import Box, Word, text_of
from vision.errors import BadImage
from vision.image_io import to_gray
from vision.ocr.base import OcrEngine, OcrResult, PageSegMode
from vision.preprocess import PreprocessSettings, binarize, word_boxes
from vision.ptz import geometry as g
from vision.ptz.calibrate import Calibration
from vision.ptz.order import mend_capital_i, restore_column_order
from vision.ptz.pictures import mask_pictures, picture_map
from vision.read_auto import reread_unsure_lines
from vision.read_page import engines_of

BOX_PAD_PX = 2  # zoom-0 pixels around each box: the wide view's blur hides the letters' edges
CUT_PAD_PX = 6  # frame pixels around each cut
MAX_SPLITS = 16  # smaller, closer views need more halvings of the page-edge box
BOARD_MARGIN_MM = 2.0  # boxes are clipped this far beyond the board (the views reach 4 mm)
PICTURE_WINDOW_MM = 6.0
# More than a bold headline's letters cover (at 0.5 the middles of its a's and o's went).
PICTURE_INK_SHARE = 0.7
MAX_LETTER_MM = 15.0  # a 40-point capital; anything larger is not a letter...
MAX_LETTERS_MM = 40.0  # ...unless it is a few bold letters run together, compact and solid
MAX_RULE_MM = 2.0  # thinner than this and longer than a letter: a rule or the page's edge
MIN_LETTERS_FILL = 0.15  # letters fill their box more than a frame does
MIN_DOT_MM = 0.2  # a full stop in 8-point print is larger


@dataclass
class WordCut:
    """One word box: where it is in zoom-0, which view it was cut from, its binarized pixels."""

    box0: Box
    view: int
    frame_box: Box  # in the corrected board frame
    enlargement: float
    binary: np.ndarray

    def as_json(self) -> dict[str, object]:
        return {
            "box": self.box0.as_list(),
            "view": self.view,
            "frame_box": self.frame_box.as_list(),
            "enlargement": round(self.enlargement, 2),
        }


@dataclass
class PtzReading:
    words: list[Word]  # boxes in zoom-0 pixels
    cuts: list[WordCut]
    layout: np.ndarray
    layout_origin_px: tuple[int, int]  # frame position of the layout's top-left pixel
    mean_enlargement: float
    boxes_found: int
    boxes_unplaced: int
    layout_boxes: list[Box] = field(default_factory=list)  # each word's box in the layout
    timings_ms: dict[str, float] = field(default_factory=dict)

    @property
    def text(self) -> str:
        return text_of(self.words)


def find_word_boxes(zoom0_gray: np.ndarray, calib: Calibration) -> tuple[list[Box], np.ndarray]:
    """Gaussian smoothing, adaptive Gaussian threshold, connected components: word boxes on
    the zoom-0 image, kept where they lie on the calibrated area."""
    ink = drop_specks(binarize(zoom0_gray, zoom0_settings(zoom0_gray)))
    boxes = word_boxes(ink)
    to_mm = np.linalg.inv(calib.h0)
    b = calib.board
    kept = []
    h, w = zoom0_gray.shape[:2]
    for box in boxes:
        cx, cy = g.apply_h(to_mm, np.array([[box.cx, box.cy]]))[0]
        if 0 <= cx <= b.width_mm and 0 <= cy <= b.height_mm:
            x, y = max(0, box.x - BOX_PAD_PX), max(0, box.y - BOX_PAD_PX)
            x2, y2 = min(w, box.x2 + BOX_PAD_PX), min(h, box.y2 + BOX_PAD_PX)
            clipped = clip_to_board(Box(x, y, x2 - x, y2 - y), calib)
            if clipped is not None:
                kept.append(clipped)
    return kept, ink


def with_text_area(boxes: list[Box]) -> list[Box]:
    """The boxes and one more around them all (split down like any other box too large for a
    view). Small print in shadow or in the dark half of a gradient is often below the wide
    view's threshold and forms no box; on a dark table the page's edge used to give such a
    box by chance, but only where the edge itself stood out. Cuts are pasted darkest-wins at
    their board position, so covering a place twice changes nothing there."""
    if not boxes:
        return boxes
    x0, y0 = min(b.x for b in boxes), min(b.y for b in boxes)
    x1, y1 = max(b.x2 for b in boxes), max(b.y2 for b in boxes)
    return [*boxes, Box(x0, y0, x1 - x0, y1 - y0)]


def clip_to_board(box: Box, calib: Calibration) -> Box | None:
    """The box without what lies beyond the board (and a small margin): the views cover the
    board and no more, so a box reaching past it (the page's own edge, where the page ends at
    the board's) would never be held by a view. A box is a rectangle in zoom-0 pixels and the
    board a trapezoid there, so large boxes are clipped again as they are split."""
    b = calib.board
    lo = np.array([-BOARD_MARGIN_MM, -BOARD_MARGIN_MM])
    hi = np.array([b.width_mm + BOARD_MARGIN_MM, b.height_mm + BOARD_MARGIN_MM])
    mm = g.apply_h(np.linalg.inv(calib.h0), g.rect_corners(box.x, box.y, box.w, box.h))
    if not (np.any(mm < lo) or np.any(mm > hi)):
        return box
    px = g.apply_h(calib.h0, np.clip(mm, lo, hi))
    x, y = max(box.x, int(np.floor(px[:, 0].min()))), max(box.y, int(np.floor(px[:, 1].min())))
    x2, y2 = min(box.x2, int(np.ceil(px[:, 0].max()))), min(box.y2, int(np.ceil(px[:, 1].max())))
    return Box(x, y, x2 - x, y2 - y) if x2 > x and y2 > y else None


def zoom0_settings(gray: np.ndarray) -> PreprocessSettings:
    """Threshold offset from the frame's own noise: print at a few pixels is faint grey, so a
    fixed offset either misses it in glare or finds noise in the dark."""
    residual = gray.astype(np.float32) - cv2.GaussianBlur(gray, (0, 0), 2.0).astype(np.float32)
    noise = 1.4826 * float(np.median(np.abs(residual - np.median(residual))))
    return PreprocessSettings(threshold_c=int(np.clip(round(3.0 * noise), 3, 12)))


def drop_specks(ink: np.ndarray, min_area_px: int = 3) -> np.ndarray:
    """Noise specks out of an ink mask. Unlike a close view's clean-up, large blobs stay: in the
    wide view small print runs together into whole paragraphs, which are split later."""
    n, labels, stats, _ = cv2.connectedComponentsWithStats(ink, connectivity=8)
    keep = stats[:, cv2.CC_STAT_AREA] >= min_area_px
    keep[0] = False
    return np.where(keep[labels], 255, 0).astype(np.uint8) if n > 1 else ink


def view_queue(box: Box, calib: Calibration) -> list[int]:
    """The views whose H1 maps the box completely into them, most central first."""
    corners = g.rect_corners(box.x, box.y, box.w, box.h)
    centre = np.array([g.FRAME_W / 2, g.FRAME_H / 2])
    queue = []
    for i, v in enumerate(calib.views):
        mapped = g.apply_h(v.h1, corners)
        if g.inside_polygon(mapped, g.frame_outline(), margin_px=2.0):
            queue.append((float(np.linalg.norm(mapped.mean(axis=0) - centre)), i))
    return [i for _, i in sorted(queue)]


def choose_view(box: Box, calib: Calibration, outlines: list[np.ndarray]) -> int | None:
    """With H = H2 . H1, the first view in the queue whose corrected outline holds the box."""
    corners = g.rect_corners(box.x, box.y, box.w, box.h)
    for i in view_queue(box, calib):
        mapped = g.apply_h(calib.views[i].h, corners)
        if g.inside_polygon(mapped, outlines[i], margin_px=CUT_PAD_PX + 1):
            return i
    return None


def split_box(box: Box, ink: np.ndarray) -> tuple[Box, Box]:
    """Two halves of a box too large for any view, cut where the ink is thinnest."""
    patch = ink[box.y : box.y2, box.x : box.x2]
    along_x = box.w * 0.75 >= box.h  # lines are wide: cut between words rather than lines
    profile = patch.sum(axis=0 if along_x else 1).astype(float)
    n = len(profile)
    lo, hi = n // 3, max(n // 3 + 1, 2 * n // 3)
    at = lo + int(np.argmin(profile[lo:hi])) if n >= 3 else max(1, n // 2)
    if along_x:
        return Box(box.x, box.y, at, box.h), Box(box.x + at, box.y, box.w - at, box.h)
    return Box(box.x, box.y, box.w, at), Box(box.x, box.y + at, box.w, box.h - at)


def assign_views(
    boxes: list[Box], ink: np.ndarray, calib: Calibration
) -> tuple[list[tuple[Box, int]], int]:
    """Each box with the view it will be cut from; boxes no view holds are split, then dropped."""
    outlines = [v.outline_in_frame() for v in calib.views]
    placed: list[tuple[Box, int]] = []
    unplaced = 0
    pending = [(b, 0) for b in boxes]
    while pending:
        box, depth = pending.pop()
        view = choose_view(box, calib, outlines)
        if view is not None:
            placed.append((box, view))
        elif depth < MAX_SPLITS and min(box.w, box.h) >= 2:
            # No piece is dropped for holding no zoom-0 ink: small print in shadow or glare
            # is often below the wide view's threshold, and such a piece may hold words.
            for half in split_box(box, ink):
                part = clip_to_board(half, calib)
                if part is not None:
                    pending.append((part, depth + 1))
        else:
            unplaced += 1
    placed.sort(key=lambda bv: (bv[0].y, bv[0].x))
    return placed, unplaced


def binarize_cut(gray: np.ndarray, frame_px_per_mm: float, level: float = 0.5) -> np.ndarray:
    """Ink black on white, thresholded half-way between the local paper and the local ink.

    The paper's level is a closing wider than any stroke, the ink's an erosion of the same
    size; cutting at mid-contrast keeps a blurred stroke its true width in glare and in
    shadow alike, and places with no contrast (bare paper) stay white."""
    k = int(frame_px_per_mm * 2.2) | 1
    # Square kernels and box blurs: separable, so a whole page of cuts stays fast.
    kernel = cv2.getStructuringElement(cv2.MORPH_RECT, (k, k))
    smooth8 = cv2.GaussianBlur(gray, (3, 3), 0)
    paper = cv2.blur(cv2.morphologyEx(smooth8, cv2.MORPH_CLOSE, kernel), (k, k)).astype(np.float32)
    ink = cv2.blur(cv2.erode(smooth8, kernel), (k, k)).astype(np.float32)
    smooth = smooth8.astype(np.float32)
    contrast = paper - ink
    threshold = ink + level * contrast
    # Noise lifted by a camera's gain makes a little contrast everywhere; print makes a lot.
    keep = (smooth < threshold) & (contrast > np.maximum(25.0, 0.35 * paper))
    # Print covers a fifth of the paper at most; where ink covers more than half of a few
    # millimetres it is a photograph, whose speckle would only confuse the page layout.
    window = int(frame_px_per_mm * PICTURE_WINDOW_MM) | 1
    density = cv2.blur(keep.astype(np.float32), (window, window))
    keep &= density < PICTURE_INK_SHARE
    return np.where(keep, 0, 255).astype(np.uint8)


def cut_word(box: Box, view_index: int, view_gray: np.ndarray, calib: Calibration) -> WordCut:
    """The word's corrected box cut from its zoomed view at the frame's (high) resolution."""
    v = calib.views[view_index]
    corners = g.apply_h(v.h, g.rect_corners(box.x, box.y, box.w, box.h))
    x0, y0 = np.floor(corners.min(axis=0)).astype(int) - CUT_PAD_PX
    x1, y1 = np.ceil(corners.max(axis=0)).astype(int) + CUT_PAD_PX
    m = g.translation(-x0, -y0) @ v.h2
    patch = cv2.warpPerspective(
        view_gray,
        m,
        (int(x1 - x0), int(y1 - y0)),
        flags=cv2.INTER_CUBIC,
        borderMode=cv2.BORDER_REPLICATE,
    )
    jac = _local_scale(v.h, np.array([box.cx, box.cy]))
    return WordCut(
        box,
        view_index,
        Box(int(x0), int(y0), int(x1 - x0), int(y1 - y0)),
        jac,
        binarize_cut(patch, calib.frame_px_per_mm),
    )


def _local_scale(h: np.ndarray, point: np.ndarray) -> float:
    p = point + np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    q = g.apply_h(h, p)
    return float(np.sqrt(abs(np.linalg.det(np.array([q[1] - q[0], q[2] - q[0]])))))


def drop_non_text(canvas: np.ndarray, frame_px_per_mm: float) -> np.ndarray:
    """White out ink that is no letter: the page's edge, rules and photographs' frames (which
    Tesseract's layout analysis would take for columns or tables) and specks smaller than a
    dot."""
    ink = (canvas < 128).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(ink, connectivity=8)
    if n <= 1:
        return canvas
    w, h = stats[:, cv2.CC_STAT_WIDTH], stats[:, cv2.CC_STAT_HEIGHT]
    big = np.maximum(w, h)
    drop = big > MAX_LETTER_MM * frame_px_per_mm
    # A bold headline's letters touch: two of them ("Wh") are wider than any one letter, but
    # they make a compact blob, while a rule is thin and a frame or the page's edge hollow or
    # far larger.
    thin = np.minimum(w, h) < MAX_RULE_MM * frame_px_per_mm
    hollow = stats[:, cv2.CC_STAT_AREA] < MIN_LETTERS_FILL * w * h
    huge = big > MAX_LETTERS_MM * frame_px_per_mm
    drop &= thin | hollow | huge
    drop |= stats[:, cv2.CC_STAT_AREA] < (MIN_DOT_MM * frame_px_per_mm) ** 2  # sensor speckle
    drop[0] = False
    out = canvas.copy()
    out[drop[labels]] = 255
    return out


def layout_words(cuts: list[WordCut]) -> tuple[np.ndarray, tuple[int, int]]:
    """Every binarized word in one large white image at its place relative to the first word.

    H2 takes every view to the same board frame, so a word's frame position is its zoom-0
    position magnified by the enlargement factor, perspective removed.
    """
    if not cuts:
        return np.full((32, 32), 255, np.uint8), (0, 0)
    margin = 40
    x0 = min(c.frame_box.x for c in cuts) - margin
    y0 = min(c.frame_box.y for c in cuts) - margin
    x1 = max(c.frame_box.x2 for c in cuts) + margin
    y1 = max(c.frame_box.y2 for c in cuts) + margin
    canvas = np.full((y1 - y0, x1 - x0), 255, np.uint8)
    for c in cuts:
        fx, fy = c.frame_box.x - x0, c.frame_box.y - y0
        region = canvas[fy : fy + c.binary.shape[0], fx : fx + c.binary.shape[1]]
        np.minimum(region, c.binary, out=region)
    return canvas, (int(x0), int(y0))


# Tesseract's mean word confidence on a line below which both engines vote (also a line with one
# word below vote.UNSURE_WORD_CONF); measured against 70 and 90 in docs/ptz.md
VOTE_BELOW_CONF = 80.0


def read_ptz(
    zoom0: np.ndarray, views: list[np.ndarray], calib: Calibration, engine: OcrEngine
) -> PtzReading:
    """The whole run time: segment, assign views, cut, layout, one Tesseract call."""
    if len(views) != len(calib.views):
        raise BadImage(f"{len(views)} zoomed views for a calibration of {len(calib.views)}")
    if zoom0 is None or zoom0.size == 0:
        raise BadImage("the zoom-0 image is empty")
    timings: dict[str, float] = {}
    t = time.perf_counter()

    def lap(name: str) -> None:
        nonlocal t
        now = time.perf_counter()
        timings[name] = (now - t) * 1000
        t = now

    gray0 = to_gray(zoom0)
    boxes, ink = find_word_boxes(gray0, calib)
    boxes = with_text_area(boxes)
    lap("segment")
    placed, unplaced = assign_views(boxes, ink, calib)
    lap("assign")
    grays = [to_gray(v) for v in views]
    cuts = [cut_word(box, i, grays[i], calib) for box, i in placed]
    lap("cut")
    pictures = picture_map(
        grays,
        [v.h2 for v in calib.views],
        (calib.board.width_mm, calib.board.height_mm),
        calib.frame_px_per_mm,
    )
    lap("pictures")
    layout, origin = layout_words(cuts)
    layout = mask_pictures(layout, pictures, origin, calib.frame_px_per_mm)
    layout = drop_non_text(layout, calib.frame_px_per_mm)
    lap("layout")
    dpi = round(calib.frame_px_per_mm * 25.4)
    # auto: Tesseract lays the words out and reads them; RapidOCR's recogniser alone (the cuts
    # need no detection) reads each line Tesseract was unsure of, and the two readings are
    # merged word by word (vision/ocr/vote.py; measured in docs/ptz.md)
    tess, rapid = engines_of(engine)
    first = tess or rapid
    assert first is not None
    result = first.recognize(layout, PageSegMode.AUTO, dpi=dpi)
    if tess is not None and rapid is not None:
        result = OcrResult(reread_unsure_lines(layout, result.words, rapid, VOTE_BELOW_CONF))
    lap("ocr")
    # Not in the paper: a column Tesseract read out of turn is put back (vision/ptz/order.py).
    ocr_words, ocr_boxes = restore_column_order(result.words, [w.box for w in result.words])
    ocr_words = mend_capital_i(ocr_words)
    lap("order")
    back = calib.h0 @ g.scaling(1 / calib.frame_px_per_mm) @ g.translation(*origin)
    words = []
    for w in ocr_words:
        c = g.apply_h(back, g.rect_corners(w.box.x, w.box.y, w.box.w, w.box.h))
        lo, hi = c.min(axis=0), c.max(axis=0)
        box0 = Box(int(lo[0]), int(lo[1]), max(1, int(hi[0] - lo[0])), max(1, int(hi[1] - lo[1])))
        words.append(Word(w.text, box0, w.conf, w.line))
    mean_enl = float(np.mean([c.enlargement for c in cuts])) if cuts else 0.0
    return PtzReading(
        words,
        cuts,
        layout,
        origin,
        mean_enl,
        len(boxes),
        unplaced,
        ocr_boxes,
        timings,
    )
