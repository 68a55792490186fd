"""RapidOCR (PP-OCR detection and recognition models on ONNX Runtime) behind OcrEngine.

Strong where Tesseract is weak: small, low-resolution and photographed print. The ``rapidocr``
wheel carries its default models; every model path is given explicitly so that it never tries
to fetch one from its hub (there is no network on the device).
"""

from __future__ import annotations

import importlib.util
import logging
import threading
from pathlib import Path
from typing import Any

import numpy as np

from vision.boxes import Box, Word
from vision.errors import MissingOcrEngine
from vision.memory import trim_heap
from vision.ocr.base import OcrEngine, OcrResult, PageSegMode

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

    def __init__(self, threads: int = 1, use_angle_cls: bool = False) -> None:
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
            self._ocr._load_det_model()
            self._ocr._load_rec_model()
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
        with self._lock:
            # every option is passed each call: rapidocr keeps the last call's options
            out = self._ocr(
                img, use_det=True, use_cls=self._use_cls, use_rec=True, return_word_box=True
            )
            txts = tuple(getattr(out, "txts", None) or ())
            scores = tuple(getattr(out, "scores", None) or ())
            found: Any = getattr(out, "boxes", None)
            quads = list(found) if txts and found is not None else []
            word_results = tuple(getattr(out, "word_results", None) or ())
            # the output holds the page and every line's crop; the detector's and recogniser's
            # freed buffers stay in the heap unless given back (100-250 MB, docs/ocr.md)
            del out
            trim_heap()
        if not txts:
            return OcrResult([])
        words: list[Word] = []
        aligned = len(word_results) == len(txts)
        for line_no, (text, score, quad) in enumerate(zip(txts, scores, quads, strict=True)):
            line_box = _quad_box(quad)
            parts = word_results[line_no] if aligned else ()
            line_words = _words_from_parts(parts, line_no) if parts else []
            if not line_words or " ".join(w.text for w in line_words).split() != text.split():
                line_words = split_line(text, line_box, float(score) * 100, line_no)
            words.extend(line_words)
        return OcrResult(words)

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
