"""Loading page images with clear errors for missing, unreadable, corrupt, empty or huge files.

The decoded size is read from the file's header before anything is decoded: a 1 MB PNG can
claim 20000 x 20000 pixels (1.2 GB decoded, minutes of work and several GB at the peak), so an
image over :data:`MAX_PIXELS` is refused with the limit and how to raise it. The C decoders
(libpng, libtiff, libjpeg, OpenCV's own log) write their warnings straight to file descriptor 2;
that is captured during decoding and becomes part of our one line, never lines of its own.
"""

from __future__ import annotations

import contextlib
import io
import logging
import os
import re
import sys
import tempfile
import warnings
from collections.abc import Iterator
from dataclasses import dataclass

import cv2
import numpy as np

from drivers.files import InputFileError, read_regular, shorten, shown
from vision.errors import BadImage

log = logging.getLogger(__name__)

# A 12 MP phone photo and a 300-dpi A3 scan (17.4 MP) fit; a 600-dpi A4 scan (34.8 MP) needs
# the limit raised. Peak memory of `read` grows by about 17.5 MB per megapixel (docs/robustness.md).
MAX_PIXELS = 18_000_000
MAX_PIXELS_ENV = "FINGEREYE_MAX_PIXELS"
MAX_FILE_BYTES = 200_000_000
_NOTE_CHARS = 160
# OpenCV's log prefix: "[ WARN:0@0.225] global grfmt_png.cpp:792 readFromStreamOrBuffer "
_OPENCV_PREFIX = re.compile(r"^\[\s*\w+:\d+@[\d.]+\]\s+(global\s+)?\S+:\d+\s+\S+\s+")


@dataclass(frozen=True)
class LoadedImage:
    """A decoded image and what the decoder complained about while decoding it (if anything)."""

    pixels: np.ndarray
    decoder_notes: str


def max_pixels_default() -> int:
    """The pixel limit in force: FINGEREYE_MAX_PIXELS when set to a positive number."""
    raw = os.environ.get(MAX_PIXELS_ENV, "")
    try:
        value = int(raw)
    except ValueError:
        return MAX_PIXELS
    return value if value > 0 else MAX_PIXELS


def load_image(path: str | os.PathLike[str], max_pixels: int | None = None) -> np.ndarray:
    """Read an image file as 8-bit BGR (or grey), or raise :class:`BadImage` saying why."""
    return load_image_noted(path, max_pixels).pixels


def load_image_noted(path: str | os.PathLike[str], max_pixels: int | None = None) -> LoadedImage:
    """:func:`load_image` that also hands back the decoder's warnings (damaged but decodable)."""
    name = shown(path)
    try:
        data = read_regular(path, "image", MAX_FILE_BYTES)
    except InputFileError as exc:
        raise BadImage(str(exc)) from None
    if not data:
        raise BadImage(f"{name} is empty")
    limit = max_pixels if max_pixels is not None else max_pixels_default()
    size = header_size(data)
    if size is None:
        raise BadImage(
            f"{name} cannot be decoded: no PNG, JPEG, TIFF, BMP, WebP or PNM header "
            "(damaged, or not an image)"
        )
    width, height = size
    if width <= 0 or height <= 0:
        raise BadImage(f"{name} cannot be decoded: its header says {width} x {height} pixels")
    if width * height > limit:
        raise BadImage(
            f"{name} is {width} x {height} pixels ({width * height / 1e6:.1f} MP), over the "
            f"{limit / 1e6:g} MP limit: use --max-pixels N or {MAX_PIXELS_ENV}=N to allow more"
        )
    with decoder_output() as notes:
        try:
            image = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_COLOR)
        except cv2.error as exc:
            log.info("OpenCV refused %s: %s", name, exc)
            image = None
    note = shorten(" ".join(notes), _NOTE_CHARS) if notes else ""
    if note:
        log.warning("decoder notes for %s: %s", name, note)
    if image is None or image.size == 0:
        why = f" ({note})" if note else " (corrupt or unsupported format)"
        raise BadImage(f"{name} cannot be decoded{why}")
    return LoadedImage(image, note)


def header_size(data: bytes) -> tuple[int, int] | None:
    """(width, height) from an image file's header without decoding it; None if unknown."""
    from PIL import Image, UnidentifiedImageError

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Pillow's own bomb warning: we judge the size below
        saved = Image.MAX_IMAGE_PIXELS
        Image.MAX_IMAGE_PIXELS = None
        try:
            with Image.open(io.BytesIO(data)) as im:
                return int(im.size[0]), int(im.size[1])
        except (UnidentifiedImageError, OSError, ValueError, SyntaxError, EOFError):
            return None
        except Exception:  # a broken header can trip any of the format plugins
            log.debug("header of an image unreadable", exc_info=True)
            return None
        finally:
            Image.MAX_IMAGE_PIXELS = saved


@contextlib.contextmanager
def decoder_output() -> Iterator[list[str]]:
    """Capture what C libraries write to fd 2 meanwhile; yields the list of lines (filled after).

    Only for the short, single-threaded moment of a decode: another thread's stderr output in
    the same moment would be captured too (it is logged, not lost).
    """
    lines: list[str] = []
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no fd 2 at all: nothing to protect
        yield lines
        return
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), 2)
        try:
            yield lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            text = sink.read(64_000).decode("utf-8", "replace")
            for line in text.splitlines():
                line = _OPENCV_PREFIX.sub("", line.strip())
                if line:
                    lines.append(line)


def to_gray(image: np.ndarray) -> np.ndarray:
    """8-bit single-channel view of an image (any depth; NaN and infinities count as black)."""
    img = np.asarray(image)
    if img.dtype != np.uint8:
        img = _to_uint8(img)
    if img.ndim == 2:
        return img
    if img.ndim != 3 or img.shape[2] not in (1, 3, 4):
        raise BadImage(f"an image of shape {img.shape} is not grey, colour or colour+alpha")
    if img.shape[2] == 1:
        return img[:, :, 0]
    code = cv2.COLOR_BGRA2GRAY if img.shape[2] == 4 else cv2.COLOR_BGR2GRAY
    return cv2.cvtColor(img, code)


def _to_uint8(img: np.ndarray) -> np.ndarray:
    # OpenCV's colour conversions take 8-bit, 16-bit and 32-bit float only: stretch to 8 bits
    # first (a camera's 16-bit frame, a float frame from a test, a frame of NaNs).
    values = np.nan_to_num(img.astype(np.float32, copy=False), nan=0.0, posinf=0.0, neginf=0.0)
    if values.size == 0:
        return values.astype(np.uint8)
    return cv2.normalize(values, None, 0, 255, cv2.NORM_MINMAX).astype(np.uint8)
