"""A printed page from a known text: rendered in a font of its script, then blurred, noised and
JPEG-compressed the way a print seen by a camera is (for languages without a real test page)."""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

# Debian's fonts (fonts-dejavu-core: Latin, Cyrillic; fonts-noto-core: Devanagari).
FONTS: dict[str, tuple[str, ...]] = {
    "Latin": ("/usr/share/fonts/truetype/dejavu/DejaVuSerif.ttf",),
    "Cyrillic": ("/usr/share/fonts/truetype/dejavu/DejaVuSerif.ttf",),
    "Devanagari": (
        "/usr/share/fonts/truetype/noto/NotoSerifDevanagari-Regular.ttf",
        "/usr/share/fonts/truetype/noto/NotoSansDevanagari-Regular.ttf",
    ),
}


@dataclass(frozen=True)
class PrintSettings:
    """How the page is printed and seen: letter size, then blur, noise and JPEG quality."""

    font_px: int = 36  # about 12 pt at 220 dpi
    width_px: int = 1700
    margin_px: int = 80
    blur_sigma: float = 1.0
    noise_sigma: float = 8.0
    jpeg_quality: int = 75
    seed: int = 7


def font_for(script: str) -> Path:
    """The first installed font for a script; FileNotFoundError names the Debian package."""
    for path in FONTS.get(script, ()):
        if Path(path).is_file():
            return Path(path)
    package = "fonts-noto-core" if script == "Devanagari" else "fonts-dejavu-core"
    raise FileNotFoundError(f"no {script} font installed: install {package}")


def wrap(text: str, font: object, width_px: int) -> list[str]:
    """Greedy line breaking at spaces to fit the width."""
    lines: list[str] = []
    for paragraph in text.splitlines():
        line = ""
        for word in paragraph.split():
            trial = f"{line} {word}".strip()
            if line and font.getlength(trial) > width_px:  # type: ignore[attr-defined]
                lines.append(line)
                line = word
            else:
                line = trial
        if line:
            lines.append(line)
    return lines


def print_page(text: str, script: str, settings: PrintSettings | None = None) -> np.ndarray:
    """A grey page image (uint8) of ``text`` as printed and photographed flat."""
    import cv2
    from PIL import Image, ImageDraw, ImageFont

    s = settings or PrintSettings()
    font = ImageFont.truetype(str(font_for(script)), s.font_px)
    lines = wrap(text, font, s.width_px - 2 * s.margin_px)
    line_h = int(s.font_px * 1.7)
    height = 2 * s.margin_px + line_h * max(len(lines), 1)
    page = Image.new("L", (s.width_px, height), 255)
    draw = ImageDraw.Draw(page)
    for i, line in enumerate(lines):
        draw.text((s.margin_px, s.margin_px + i * line_h), line, fill=20, font=font)
    img: np.ndarray = np.asarray(page, dtype=np.float32)
    if s.blur_sigma > 0:
        img = np.asarray(cv2.GaussianBlur(img, (0, 0), s.blur_sigma))
    rng = np.random.default_rng(s.seed)
    noisy = img + rng.normal(0.0, s.noise_sigma, img.shape)
    img8 = np.clip(noisy, 0, 255).astype(np.uint8)
    buf = io.BytesIO()
    Image.fromarray(img8).save(buf, format="JPEG", quality=s.jpeg_quality)
    buf.seek(0)
    return np.asarray(Image.open(buf).convert("L"))
