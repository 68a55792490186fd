"""The reader's language in the app: the ``--lang`` option and what is read when a pack is missing.

The mapping itself is data in ``profiles/languages.py``; this module turns a setting (``de``,
``de+en``, ``auto``) into the Tesseract languages actually installed here, with one clear notice
when some are missing, so reading falls back to the others (or English) and never crashes.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from app.errors import UsageError
from app.i18n import N_, _
from profiles import languages
from profiles.errors import InvalidSetting
from vision.ocr import installed_languages

LANG_HELP = (
    "the page's language: " + ", ".join(languages.LANGUAGES) + "; several for OCR like de+en"
    " (the first is brailled and spoken); auto detects it. Voice commands stay English."
)
#: Said once when the app speaks another language: the recogniser knows only US English.
VOICE_COMMANDS_NOTICE = N_("Voice commands stay in English.")


def add_lang_argument(parser: argparse.ArgumentParser, default: str | None = None) -> None:
    """``--lang CODE``: the same option on read, follow, braille and demo."""
    parser.add_argument("--lang", metavar="CODE", default=default, help=LANG_HELP)


def checked(value: str | None, fallback: str = languages.DEFAULT) -> str:
    """A language setting normalised, or a usage error (exit 2) naming the known codes."""
    try:
        return languages.normalise(value or fallback)
    except InvalidSetting as exc:
        raise UsageError(str(exc)) from exc


@dataclass(frozen=True)
class OcrLanguages:
    """What Tesseract is asked to read, and what the reader is told about it."""

    setting: str  # the setting asked for: de+en
    tesseract: str  # what is installed and used: deu+eng
    notice: str | None = None  # one line when a pack is missing, else None

    @property
    def reader(self) -> languages.Language:
        """The row of the reader's language (braille, voice, the app's words)."""
        return languages.primary(self.setting)


def ocr_languages(setting: str, installed: Iterable[str] | None = None) -> OcrLanguages:
    """The installed subset of a setting's Tesseract languages, English if none is there."""
    setting = checked(setting)
    have = frozenset(installed_languages() if installed is None else installed)
    wanted = languages.tesseract_codes(setting)
    present = [code for code in wanted if code in have]
    missing = [code for code in wanted if code not in have]
    if not missing:
        return OcrLanguages(setting, "+".join(present))
    names = ", ".join(_name_of(code) for code in missing)
    packages = " ".join(f"tesseract-ocr-{code}" for code in missing)
    if present:
        use = ", ".join(_name_of(code) for code in present)
        return OcrLanguages(
            setting,
            "+".join(present),
            _("No OCR data for {names} ({packages} is not installed): reading as {use}.").format(
                names=names, packages=packages, use=use
            ),
        )
    return OcrLanguages(
        setting,
        "eng",
        _("No OCR data for {names} ({packages} is not installed): reading as English.").format(
            names=names, packages=packages
        ),
    )


def _name_of(tesseract_code: str) -> str:
    for row in languages.LANGUAGES.values():
        if row.tesseract == tesseract_code:
            return row.name
    return tesseract_code


def tell(notice: str | None, out: Callable[[str], object]) -> None:
    """Say a fallback notice once, if there is one."""
    if notice:
        out(notice)


# One Tesseract model per script reads enough of a page to tell its language by common words.
_FIRST_PASS = {"Latin": "eng", "Cyrillic": "rus", "Devanagari": "hin"}


def detect_page_language(
    image: np.ndarray, engine_name: str | None = None, installed: Iterable[str] | None = None
) -> languages.Language:
    """The page's language: one pass per installed script model, then common words.

    The pass whose text is surest (Tesseract's mean confidence) gives the script; that text's
    common words then choose the language among that script's rows. English if nothing tells.
    """
    from vision.ocr import best_engine
    from vision.read_page import read_page

    have = frozenset(installed_languages() if installed is None else installed)
    best_text, best_conf = "", -1.0
    for code in _FIRST_PASS.values():
        if code not in have:
            continue
        engine = best_engine(engine_name, lang=code)
        try:
            reading = read_page(image, engine)
        finally:
            engine.close()
        conf = sum(w.conf for w in reading.words) / len(reading.words) if reading.words else 0.0
        if conf > best_conf:
            best_text, best_conf = reading.text, conf
    guess = languages.guess_from_text(best_text)
    return guess or languages.get(languages.DEFAULT)
