"""`fingereye demo`: the main job on the embedded default, in the TUI or headless."""

from __future__ import annotations

import argparse
import sys

from app.commands.tui import add_interface_options, is_terminal, run_interface
from app.errors import BadInput, ExitCode
from app.languages import add_lang_argument
from app.output import emit_json, warn


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("demo", help="read the bundled sample page to the glove and speech")
    p.add_argument("--headless", action="store_true", help="no full-screen interface")
    p.add_argument("--seconds", type=float, help="stop after this many seconds (headless)")
    p.add_argument(
        "--wpm", type=int, help="reading speed in words per minute (default: the profile's, or 60)"
    )
    p.add_argument(
        "--grade", type=int, choices=[1, 2], help="braille grade (default: the profile's, or 2)"
    )
    p.add_argument("--no-speech", action="store_true", help="braille only")
    p.add_argument("--page", help="read this page image instead of the sample")
    p.add_argument("--json", action="store_true", help="print a JSON summary at the end (headless)")
    add_lang_argument(p)
    add_interface_options(p, no_speech=False)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> ExitCode:
    if args.wpm is not None and not 10 <= args.wpm <= 400:
        raise BadInput(f"reading speed {args.wpm} wpm is outside 10-400")
    if args.seconds is not None and args.seconds <= 0:
        raise BadInput("--seconds must be positive")
    if args.headless or args.json or args.seconds is not None:
        return run_headless(args)
    args.user = args.user or "guest"  # the demo's reading goes to the guest's log by default
    if args.plain:
        return run_interface(args)
    if not is_terminal():
        warn("fingereye: no terminal here, so the demo runs headless (--headless says so).")
        return run_headless(args)
    return run_interface(args)


def run_headless(args: argparse.Namespace) -> ExitCode:
    """The non-TUI run: the page's words to the (simulated) glove and to speech, each word's
    braille shown on stdout for a sighted helper, and the session in the log."""
    args.wpm = args.wpm or 60
    args.grade = args.grade or 2
    from app import paths
    from app.commands.glove import open_glove
    from app.commands.tui import language_option
    from app.demo import page_words, run_demo, sample_page_path, word_printer
    from app.languages import ocr_languages
    from app.presenter import PresenterSettings
    from app.sessions.adapters import logged_session
    from app.sessions.live import glove_listener, presenter_listener
    from drivers.speech.base import EspeakSpeech, NullSpeech, SpeechOutput
    from profiles import languages

    setting = language_option(args) or languages.DEFAULT
    page = args.page or sample_page_path()
    if setting == languages.AUTO:
        from app.languages import detect_page_language
        from vision.image_io import load_image

        setting = detect_page_language(load_image(page)).code
    ocr = ocr_languages(setting)
    if ocr.notice:
        warn(ocr.notice)
    words = page_words(page, args.grade, language=setting)
    mode = "braille" if args.no_speech else "both"
    settings = PresenterSettings(
        mode=mode,
        reading_speed_wpm=args.wpm,
        grade=args.grade,
        speech_rate_wpm=max(120, min(450, args.wpm * 2)),
        speech_voice=ocr.reader.voice,
        language=ocr.reader.code,
    )
    speech: SpeechOutput
    if args.no_speech or not EspeakSpeech.check():
        speech = NullSpeech()
    else:
        speech = EspeakSpeech(rate_wpm=settings.speech_rate_wpm, voice=settings.speech_voice)
        if getattr(getattr(speech, "player", None), "name", "") == "null":
            warn("No sound card found: speech goes to a silent sink.")
    try:
        glove = open_glove(args.bus, args.profile)  # the profile's limits and electrode gains
    except BaseException:
        speech.close()
        raise
    profile = {"reading_speed_wpm": args.wpm, "grade": args.grade, "page": str(page)}
    if args.profile:
        profile |= {"profile": args.profile, "electrode_gains": list(glove.driver.electrode_gains)}
    listeners = [] if args.json else [word_printer(sys.stdout)]
    try:
        # Every reading session goes to the session log, the demo's too.
        user = args.user or args.profile or "guest"
        with logged_session(paths.database_path(), user, profile, mode, speech) as session:
            glove.driver.add_listener(glove_listener(session))
            presented = run_demo(
                words,
                glove,
                speech,
                settings,
                args.seconds,
                [*listeners, presenter_listener(session)],
            )
    finally:
        glove.close()  # every electrode at zero, whatever happened
        speech.close()
    if args.json:
        emit_json(
            {
                "page": str(page),
                "words_on_page": len(words),
                "words_presented": presented,
                "glove": "simulated" if args.bus is None else f"i2c-{args.bus}",
            }
        )
    return ExitCode.OK
