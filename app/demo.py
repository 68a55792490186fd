"""The headless demo: the bundled sample page read word by word to braille and speech."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from app.braille import BrailleTranslator
from drivers.braille_out.base import BrailleOutput
from drivers.speech.base import SpeechOutput
from vision.boxes import Word
from vision.image_io import load_image
from vision.ocr import best_engine
from vision.read_page import read_page


def sample_page_path() -> Path:
    return Path(str(resources.files("app") / "data" / "sample_page.tif"))


@dataclass(frozen=True)
class DemoWord:
    text: str
    cells: tuple[int, ...]
    line: int


def page_words(image_path: Path, grade: int = 2, code: str = "ueb") -> list[DemoWord]:
    """OCR a page and translate each line in context, sliced into words."""
    engine = best_engine()
    try:
        reading = read_page(load_image(image_path), engine)
    finally:
        engine.close()
    translator = BrailleTranslator(grade, code)
    out: list[DemoWord] = []
    for line_no, words in _lines(reading.words):
        line_text = " ".join(w.text for w in words)
        for bw in translator.translate(line_text).words:
            out.append(DemoWord(bw.text, bw.cells, line_no))
    return out


def _lines(words: list[Word]) -> Iterator[tuple[int, list[Word]]]:
    current: list[Word] = []
    for w in words:
        if current and w.line != current[-1].line:
            yield current[-1].line, current
            current = []
        current.append(w)
    if current:
        yield current[-1].line, current


def run_demo(
    words: list[DemoWord],
    braille: BrailleOutput,
    speech: SpeechOutput,
    reading_speed_wpm: int = 60,
    seconds: float | None = None,
    clock: Callable[[], float] = time.monotonic,
    sleep: Callable[[float], None] = time.sleep,
) -> int:
    """Present the words at a readable pace; returns how many were presented."""
    word_s = 60.0 / reading_speed_wpm
    start = clock()
    presented = 0
    previous_line = None
    for word in words:
        if seconds is not None and clock() - start >= seconds:
            break
        if previous_line is not None and word.line != previous_line:
            sleep(word_s * 0.5)  # a longer pause at a line end, as a braille reader has
        previous_line = word.line
        t0 = clock()
        braille.show(word.cells, word.text)
        speech.speak(word.text)
        speech.wait(timeout_s=word_s * 4)
        remaining = word_s - (clock() - t0)
        if remaining > 0:
            sleep(remaining)
        presented += 1
    braille.clear()
    return presented
