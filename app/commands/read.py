"""`fingereye read IMAGE`: a page image as text, braille and speech."""

from __future__ import annotations

import argparse
import time

from app.braille import BrailleTranslator
from app.errors import BadInput, ExitCode
from app.hyphenation import rejoin_lines
from app.languages import add_lang_argument, checked, detect_page_language, ocr_languages
from app.output import emit_json, say, warn, writable_target
from drivers.speech.synth import Pyttsx3Synth, write_wav
from profiles import languages
from vision.image_io import MAX_PIXELS_ENV, load_image_noted, max_pixels_default
from vision.ocr import best_engine
from vision.ocr.select import ENGINE_CHOICES
from vision.read_page import read_page_with_fallback


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("read", help="read a page image aloud and in braille")
    p.add_argument("image", help="page image (TIFF, PNG, JPEG)")
    p.add_argument("--mode", choices=["braille", "audio", "both"], default="braille")
    p.add_argument("--grade", type=int, choices=[1, 2], default=2, help="braille grade")
    p.add_argument("--code", choices=["ueb", "ebae"], default="ueb", help="braille code")
    p.add_argument("--wav", metavar="FILE", help="write the speech to FILE instead of playing it")
    p.add_argument("--rate", type=int, default=175, metavar="WPM", help="speech rate")
    add_engine_options(p)
    p.add_argument(
        "--max-pixels", type=int, metavar="N",
        help=f"refuse images over N pixels (default {max_pixels_default():,}; or {MAX_PIXELS_ENV})",
    )  # fmt: skip
    add_lang_argument(p)
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> ExitCode:
    if not 80 <= args.rate <= 450:
        raise BadInput(f"speech rate {args.rate} wpm is outside 80-450")
    if args.max_pixels is not None and not 1 <= args.max_pixels <= 2_000_000_000:
        raise BadInput(f"--max-pixels {args.max_pixels} is outside 1-2000000000")
    setting = checked(args.lang or profile_language(args))
    loaded = load_image_noted(args.image, args.max_pixels)
    if loaded.decoder_notes:
        warn(f"fingereye: warning: the image is damaged, read as far as it decodes: "
             f"{loaded.decoder_notes}")  # fmt: skip
    image = loaded.pixels
    t0 = time.perf_counter()
    detected = None
    if setting == languages.AUTO:
        detected = detect_page_language(image, engine_name(args)).code
        setting = detected
    ocr = ocr_languages(setting)
    if ocr.notice:
        warn(ocr.notice)
    engine = best_engine(engine_name(args), lang=ocr.tesseract)
    try:
        reading, engine_used = read_page_with_fallback(image, engine)
    finally:
        engine.close()
    reader = ocr.reader
    # Words the page splits across lines with a hyphen are brailled and spoken whole; "text"
    # stays the page's lines as printed (what OCR is scored against).
    text = "\n".join(rejoin_lines(reading.text.splitlines(), reader.code))
    translator = BrailleTranslator(args.grade, args.code, reader.code)
    braille_lines = [translator.translate(line).unicode for line in text.splitlines()]
    braille = "\n".join(braille_lines)
    spoken: dict[str, object] | None = None
    if args.mode in ("audio", "both") or args.wav:
        spoken = _speak(text, args.rate, args.wav, reader.voice)
    if args.json:
        doc: dict[str, object] = {
            "text": reading.text,
            "reading_text": text,
            "words": [w.as_json() for w in reading.words],
            "braille": braille,
            "grade": args.grade,
            "code": args.code,
            "engine": engine_used,
            "path": reading.path,
            "language": reader.code,
            "ocr_languages": ocr.tesseract,
            "table": translator.table,
            "timings_ms": {k: round(v, 1) for k, v in reading.timings_ms.items()},
            "total_ms": round((time.perf_counter() - t0) * 1000, 1),
        }
        if detected is not None:
            doc["detected_language"] = detected
        if ocr.notice:
            doc["notice"] = ocr.notice
        if spoken is not None:
            doc["speech"] = spoken
        emit_json(doc)
    else:
        if not text:
            say("No text found on the page.")
        elif args.mode in ("braille", "both"):
            for line, cells in zip(text.splitlines(), braille_lines, strict=True):
                say(line)
                say(cells)
        else:
            say(text)
    return ExitCode.OK


def add_engine_options(p: argparse.ArgumentParser) -> None:
    """--engine, and --profile whose ocr_engine setting applies when --engine is not given."""
    p.add_argument(
        "--engine",
        choices=ENGINE_CHOICES,
        help="OCR engine: auto (default: Tesseract and RapidOCR, each where it reads best), "
        "tesseract, rapidocr (tesserocr, pytesseract: one way of running Tesseract)",
    )
    if not any(a.dest == "profile" for a in p._actions):
        p.add_argument(
            "--profile", metavar="NAME", help="read with this profile's OCR engine and language"
        )


def engine_name(args: argparse.Namespace) -> str:
    """The OCR engine asked for: --engine, else the profile's ocr_engine, else auto."""
    if getattr(args, "engine", None):
        return str(args.engine)
    name = getattr(args, "profile", None)
    if name:
        from app import paths
        from profiles.errors import ProfileError
        from profiles.store import ProfileStore

        try:
            with ProfileStore.open(paths.database_path()) as store:
                return store.get(name).ocr_engine
        except ProfileError as exc:
            raise BadInput(f"profile {name}: {exc}") from None
    return "auto"


def profile_language(args: argparse.Namespace) -> str | None:
    """The --profile's language setting (read when --lang is not given), else None."""
    name = getattr(args, "profile", None)
    if not name:
        return None
    from app import paths
    from profiles.errors import ProfileError
    from profiles.store import ProfileStore

    try:
        with ProfileStore.open(paths.database_path()) as store:
            return str(store.get(name).language)
    except ProfileError as exc:
        raise BadInput(f"profile {name}: {exc}") from None


def _speak(text: str, rate: int, wav: str | None, voice: str | None = None) -> dict[str, object]:
    synth = Pyttsx3Synth(rate_wpm=rate, voice=voice)
    try:
        clip = synth.render(text or "No text found on the page.")
    finally:
        synth.close()
    if wav:
        writable_target(wav)  # never over a device, a FIFO or a link
        try:
            write_wav(clip, wav)
        except OSError as exc:
            raise BadInput(f"cannot write {wav}: {exc.strerror or exc}") from exc
        return {"wav": wav, "duration_s": round(clip.duration_s, 3)}
    from drivers.audio_out import open_player

    player = open_player()
    player.play(clip)
    player.wait(clip.duration_s + 5)
    player.close()
    return {"player": player.name, "duration_s": round(clip.duration_s, 3)}
