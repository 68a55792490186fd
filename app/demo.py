"""The headless demo: the bundled sample page read word by word to braille and speech."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TextIO

from app.braille import BrailleTranslator
from app.presenter import (
    PageEnded,
    PageWord,
    Presenter,
    PresenterEvent,
    PresenterSettings,
    WordPresented,
)
from drivers.braille_out.base import BrailleOutput
from drivers.cells import to_unicode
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


def page_words(
    image_path: Path, grade: int = 2, code: str = "ueb", language: str = "en"
) -> list[DemoWord]:
    """OCR a page and translate each line in context, sliced into words.

    ``language`` is a profile's setting (``de``, ``de+en``): its installed OCR languages read
    the page (English when none is: see ``app.languages.ocr_languages``), the first one's
    braille tables translate it; ``auto`` detects the page's language first.
    """
    from app.languages import checked, detect_page_language, ocr_languages

    image = load_image(image_path)
    if checked(language) == "auto":
        language = detect_page_language(image).code
    ocr = ocr_languages(language)
    engine = best_engine(lang=ocr.tesseract)
    try:
        reading = read_page(image, engine)
    finally:
        engine.close()
    translator = BrailleTranslator(grade, code, ocr.reader.code)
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
    settings: PresenterSettings,
    seconds: float | None = None,
    listeners: Sequence[Callable[[PresenterEvent], None]] = (),
    stop: threading.Event | None = None,
) -> int:
    """Present the words through the presenter until the page ends, ``seconds`` pass or
    ``stop`` is set (a prolonged-use limit).

    Returns how many words were presented.
    """
    page = [PageWord(w.text, w.line, w.cells) for w in words]
    presented: list[int] = []
    ended = threading.Event()

    def count(event: PresenterEvent) -> None:
        if isinstance(event, WordPresented):
            presented.append(event.index)
        elif isinstance(event, PageEnded):
            ended.set()

    translator = BrailleTranslator(settings.grade, settings.code)
    presenter = Presenter(braille, speech, translator, settings)
    presenter.add_listener(count)
    for listener in listeners:
        presenter.add_listener(listener)
    deadline = None if seconds is None else time.monotonic() + seconds
    with presenter:
        presenter.load_page(page)
        while not ended.is_set() and not (stop is not None and stop.is_set()):
            remaining = None if deadline is None else deadline - time.monotonic()
            if remaining is not None and remaining <= 0:
                break
            ended.wait(0.1 if remaining is None else min(0.1, remaining))
    braille.clear()
    return len(presented)


def word_printer(stream: TextIO) -> Callable[[PresenterEvent], None]:
    """What a sighted helper sees: each presented word's braille and print, one line each."""

    def show(event: PresenterEvent) -> None:
        if isinstance(event, WordPresented):
            stream.write(f"{to_unicode(event.cells)}  {event.text}\n")
            stream.flush()

    return show
