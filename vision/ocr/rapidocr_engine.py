"""RapidOCR (PP-OCR detection and recognition models on ONNX Runtime) behind OcrEngine.

Strong where Tesseract is weak: small, low-resolution and photographed print. The ``rapidocr``
wheel carries its default models; every model path is given explicitly so that it never tries
to fetch one from its hub (there is no network on the device).
"""

from __future__ import annotations

import importlib.util
import logging
import math
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vision.boxes import Box, Word
from vision.errors import MissingOcrEngine
from vision.memory import trim_heap
from vision.ocr.base import DEFAULT_LANG, OcrEngine, OcrResult, PageSegMode

# The models shipped inside the rapidocr 3.10 wheel (its config.yaml defaults).
DET_MODEL = "PP-OCRv6_det_small.onnx"
REC_MODEL = "PP-OCRv6_rec_small.onnx"
CLS_MODEL = "ch_ppocr_mobile_v2.0_cls_mobile.onnx"
# Its detector enlarges a page until its short side is this long; 736 (its default) reads the
# 640-px page best, larger only costs time.
DET_LIMIT_SIDE_PX = 736
MAX_SIDE_PX = 2000
# A crop shorter than this is enlarged before recognition (the recogniser works at 48 px).
REC_MIN_HEIGHT_PX = 32
# Lines recognised one at a time, not rapidocr's 6: its recogniser scores every position of a
# line against 18,710 characters, so a batch of 6 wide lines (all padded to the widest) makes a
# 47 MB output and several such buffers at once. One line at a time measured 397 against 672 MB
# peak on a 640-px page, less CPU (no padding), the same words (docs/ocr.md).
REC_BATCH = 1


def _models_dir() -> Path | None:
    spec = importlib.util.find_spec("rapidocr")
    if spec is None or spec.origin is None:
        return None
    return Path(spec.origin).parent / "models"


def models_present() -> list[Path]:
    """The bundled model files that are missing (empty when all are there)."""
    folder = _models_dir()
    if folder is None:
        return [Path(DET_MODEL), Path(REC_MODEL), Path(CLS_MODEL)]
    return [folder / m for m in (DET_MODEL, REC_MODEL, CLS_MODEL) if not (folder / m).is_file()]


class RapidOcrEngine(OcrEngine):
    name = "rapidocr"

    def __init__(
        self, threads: int = 1, use_angle_cls: bool = False, lang: str = DEFAULT_LANG
    ) -> None:
        # One model reads every Latin-script language it is offered for (select.RAPIDOCR_LANGS);
        # ``lang`` records the reader's, as a Tesseract engine's does.
        self.lang = lang
        if not self.check():
            raise MissingOcrEngine(
                "RapidOCR is not installed or its models are missing: pip install rapidocr "
                "onnxruntime"
            )
        folder = _models_dir()
        assert folder is not None
        try:
            from rapidocr import RapidOCR
        except ImportError as exc:  # onnxruntime or a dependency broken
            raise MissingOcrEngine(f"RapidOCR cannot be imported: {exc}") from exc
        # rapidocr logs every model it loads at INFO on its own handler
        logging.getLogger("RapidOCR").setLevel(logging.ERROR)
        params: dict[str, Any] = {
            "Global.log_level": "error",
            "Global.use_cls": use_angle_cls,
            "Global.max_side_len": MAX_SIDE_PX,
            "Det.model_path": str(folder / DET_MODEL),
            "Det.limit_side_len": DET_LIMIT_SIDE_PX,
            "Rec.model_path": str(folder / REC_MODEL),
            "Rec.rec_batch_num": REC_BATCH,
            "Cls.model_path": str(folder / CLS_MODEL),
            "EngineConfig.onnxruntime.intra_op_num_threads": threads,
            "EngineConfig.onnxruntime.inter_op_num_threads": 1,
        }
        try:
            self._ocr: Any = RapidOCR(params=params)
            # load the models now, once, rather than on the first page
            detector: Any = self._ocr._load_det_model()
            detector.session.session = _detector_session(folder / DET_MODEL, threads)
            self._ocr._load_rec_model()
            trim_heap()  # loading parses the models in buffers it then frees
        except Exception as exc:  # onnxruntime raises many kinds on a bad model
            raise MissingOcrEngine(f"RapidOCR could not load its models: {exc}") from exc
        self._use_cls = use_angle_cls
        self._lock = threading.Lock()

    @classmethod
    def check(cls) -> bool:
        if importlib.util.find_spec("rapidocr") is None:
            return False
        if importlib.util.find_spec("onnxruntime") is None:
            return False
        return not models_present()

    def recognize(
        self, image: np.ndarray, psm: PageSegMode = PageSegMode.AUTO, dpi: int = 300
    ) -> OcrResult:
        """Words with boxes; lines in the detector's order (top to bottom), conf 0-100."""
        img = _as_bgr(image)
        if psm in (PageSegMode.SINGLE_WORD, PageSegMode.SINGLE_LINE):
            return self._recognize_line(img)
        lines: list[_Line] = []
        with self._lock:
            trim_heap()  # what earlier work freed, before the detector's peak
            page, ratio = _within_bounds(img)
            for y0, y1, core0, core1 in detection_strips(page.shape[0], page.shape[1]):
                for line in self._read_region(page[y0:y1]):
                    line = line.moved(y0, (1.0, 1.0))
                    if core0 <= line.centre_y < core1:  # a line in two strips counts once
                        lines.append(line.moved(0, ratio))
                # the detector's and recogniser's freed buffers stay in the heap unless given
                # back (100-250 MB after a page, docs/ocr.md)
                trim_heap()
        words: list[Word] = []
        for line_no, line in enumerate(lines):
            line_box = _quad_box(line.quad)
            line_words = _words_from_parts(line.parts, line_no) if line.parts else []
            if not line_words or " ".join(w.text for w in line_words).split() != line.text.split():
                line_words = split_line(line.text, line_box, line.score * 100, line_no)
            words.extend(line_words)
        return OcrResult(words)

    def _read_region(self, img: np.ndarray) -> list[_Line]:
        """Detection and recognition of one image (a page or one strip of it)."""
        # every option is passed each call: rapidocr keeps the last call's options
        out = self._ocr(
            img, use_det=True, use_cls=self._use_cls, use_rec=True, return_word_box=True
        )
        txts = tuple(getattr(out, "txts", None) or ())
        scores = tuple(getattr(out, "scores", None) or ())
        found: Any = getattr(out, "boxes", None)
        quads = list(found) if txts and found is not None else []
        word_results = tuple(getattr(out, "word_results", None) or ())
        del out  # it holds the image and every line's crop
        aligned = len(word_results) == len(txts)
        return [
            _Line(
                text,
                float(score),
                np.asarray(quad, dtype=float).reshape(-1, 2),
                tuple(word_results[i]) if aligned and word_results[i] else (),
            )
            for i, (text, score, quad) in enumerate(zip(txts, scores, quads, strict=True))
        ]

    def _recognize_line(self, img: np.ndarray) -> OcrResult:
        """Recognition alone on a crop holding one line or word (no detection)."""
        h, w = img.shape[:2]
        if h < REC_MIN_HEIGHT_PX:
            import cv2

            f = REC_MIN_HEIGHT_PX / max(h, 1)
            img = cv2.resize(img, None, fx=f, fy=f, interpolation=cv2.INTER_CUBIC)
        with self._lock:
            out = self._ocr(img, use_det=False, use_cls=False, use_rec=True, return_word_box=False)
        txts = getattr(out, "txts", None)
        if not txts or not txts[0].strip():
            return OcrResult([])
        text = txts[0].strip()
        conf = float(out.scores[0]) * 100
        return OcrResult(split_line(text, Box(0, 0, w, h), conf, 0))

    def close(self) -> None:
        with self._lock:
            self._ocr = None


# The detector's peak memory grows with its input: about 235 MB a megapixel over the engine's
# ~190 MB (a 796 x 1609 receipt 609 MB, the 640-px pages ~410 MB). A page larger than this is
# detected in horizontal strips that overlap by more than a line, each tall enough that the
# detector scales it as it would the page.
DET_STRIP_PIXELS = 800_000
DET_MIN_SIDE_PX = DET_LIMIT_SIDE_PX  # the detector enlarges a page whose short side is shorter


def detection_strips(height: int, width: int) -> list[tuple[int, int, int, int]]:
    """(top, bottom, core top, core bottom) rows of the strips a page is detected in.

    A line belongs to the strip whose core holds its centre; each strip reaches ``overlap``
    rows beyond its core, so a line shorter than that is whole in the strip that keeps it."""
    short = min(height, width)
    det_scale = max(1.0, DET_MIN_SIDE_PX / max(short, 1))
    det_pixels = height * width * det_scale**2
    # a strip as short as the page's short side (or the detector's 736 px, where the page's is
    # longer) is scaled by the detector as the page would be
    min_rows = min(width, DET_MIN_SIDE_PX)
    count = min(math.ceil(det_pixels / DET_STRIP_PIXELS), round(height / max(min_rows, 1)))
    if count < 2 or height <= min_rows:
        return [(0, height, 0, height)]
    core = math.ceil(height / count)
    overlap = max(64, width // 8)
    strips = []
    for k in range(count):
        core0, core1 = k * core, min(height, (k + 1) * core)
        if core0 >= core1:
            break
        top, bottom = max(0, core0 - overlap), min(height, core1 + overlap)
        top = max(0, min(top, bottom - min_rows))
        bottom = min(height, max(bottom, top + min_rows))
        strips.append((top, bottom, core0, core1))
    return strips


@dataclass(frozen=True)
class _Line:
    text: str
    score: float
    quad: np.ndarray  # corner points (x, y)
    parts: tuple[Any, ...]  # rapidocr's (text, score, quad) per word

    @property
    def centre_y(self) -> float:
        return float(self.quad[:, 1].mean())

    def moved(self, dy: float, ratio: tuple[float, float]) -> _Line:
        """Shifted down by ``dy`` rows, then divided by ``ratio`` (x, y: back to the page)."""
        shift = np.array([0.0, dy])
        scale = np.array(ratio)

        def place(quad: Any) -> np.ndarray:
            return (np.asarray(quad, dtype=float).reshape(-1, 2) + shift) / scale

        parts = tuple((p[0], p[1], None if p[2] is None else place(p[2])) for p in self.parts)
        return _Line(self.text, self.score, place(self.quad), parts)


def _detector_session(model: Path, threads: int) -> Any:
    """The detector's ONNX Runtime session without the layout-changing (NCHWc) optimisations:
    its peak on a 640-px page measured 322-328 MB against 370-391 MB, the same words, no
    measurable CPU cost (docs/ocr.md)."""
    import onnxruntime as ort

    options = ort.SessionOptions()
    options.log_severity_level = 4
    options.intra_op_num_threads = threads
    options.inter_op_num_threads = 1
    options.enable_cpu_mem_arena = False
    options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_EXTENDED
    return ort.InferenceSession(
        str(model), sess_options=options, providers=["CPUExecutionProvider"]
    )


def _within_bounds(img: np.ndarray) -> tuple[np.ndarray, tuple[float, float]]:
    """The page as rapidocr would first resize it (long side at most MAX_SIDE_PX), and the
    ratios (x, y) of that size to the page's."""
    from rapidocr.utils.process_img import resize_image_within_bounds

    h, w = img.shape[:2]
    if max(h, w) <= MAX_SIDE_PX:
        return img, (1.0, 1.0)
    page = resize_image_within_bounds(img, 30, MAX_SIDE_PX)[0]
    return page, (page.shape[1] / w, page.shape[0] / h)


def _as_bgr(image: np.ndarray) -> np.ndarray:
    import cv2

    img = np.ascontiguousarray(image)
    if img.ndim == 2:
        return cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    if img.shape[2] == 4:
        return cv2.cvtColor(img, cv2.COLOR_BGRA2BGR)
    return img


def _quad_box(quad: Any) -> Box:
    pts = np.asarray(quad, dtype=float).reshape(-1, 2)
    x0, y0 = np.floor(pts.min(axis=0))
    x1, y1 = np.ceil(pts.max(axis=0))
    return Box(int(x0), int(y0), max(1, int(x1 - x0)), max(1, int(y1 - y0)))


def _words_from_parts(parts: Any, line_no: int) -> list[Word]:
    words = []
    for part in parts:
        text, score, quad = part[0], part[1], part[2]
        if quad is None or not str(text).strip():
            continue
        for piece in str(text).split():
            words.append(Word(piece, _quad_box(quad), float(score) * 100, line_no))
    # a "word" RapidOCR gave with an inner space shares one box: split it by characters
    out: list[Word] = []
    i = 0
    while i < len(words):
        j = i
        while j + 1 < len(words) and words[j + 1].box == words[i].box:
            j += 1
        if j > i:
            group = words[i : j + 1]
            out.extend(
                split_line(" ".join(w.text for w in group), group[0].box, group[0].conf, line_no)
            )
        else:
            out.append(words[i])
        i = j + 1
    return out


def split_line(text: str, box: Box, conf: float, line_no: int) -> list[Word]:
    """Words of a line whose box alone is known, spread over it by character count."""
    pieces = text.split()
    if not pieces:
        return []
    total = len(text.strip())
    px_per_char = box.w / max(total, 1)
    words = []
    pos = 0
    stripped = text.strip()
    for piece in pieces:
        start = stripped.index(piece, pos)
        pos = start + len(piece)
        x = box.x + round(start * px_per_char)
        w = max(1, round(len(piece) * px_per_char))
        words.append(Word(piece, Box(x, box.y, w, box.h), conf, line_no))
    return words
