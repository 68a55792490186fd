"""`fingereye demo`: the main job on the embedded default, in the TUI or headless."""

from __future__ import annotations

import argparse
import sys
import threading
from typing import TYPE_CHECKING

from app.commands.tui import add_interface_options, is_terminal, reading_sources, run_interface
from app.errors import BadInput, ExitCode, FingerEyeError
from app.languages import add_lang_argument
from app.output import emit_json, warn
from app.reading.backend import EventKind, ReadingEvent, ReadingMode, Tracking
from drivers.cells import to_unicode

if TYPE_CHECKING:
    from app.reading.profiles import TuiProfile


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
    """The non-TUI run on the reading engine: the simulated finger reads the page (or, with
    --read-to-me, the page is paced) to the glove (simulated unless --bus) and to speech, each
    word's braille shown on stdout for a sighted helper, and the session in the log."""
    from app import paths
    from app.reading.engine import open_reading
    from app.reading.live_session import SessionConfig
    from app.sessions.live import usage_speaker

    profile = _demo_profile(args)
    sources = reading_sources(args, speech=not args.no_speech)
    session = SessionConfig(
        paths.database_path(),
        user=args.user or args.profile or "guest",
        comfort_interval_s=None,
        page=str(sources.frames.page or sources.frames.description),
    )
    reading = open_reading(profile, sources, session=session, read_page_first=True)
    backend = reading.backend
    presented = 0
    done = threading.Event()
    limit_reached = threading.Event()

    def at_limit() -> None:
        limit_reached.set()
        done.set()

    driver = reading.outputs.driver
    if driver is not None:
        # The glove service's prolonged-use warnings spoken; at the limit it has ramped the
        # glove down, and the demo ends there.
        driver.add_listener(usage_speaker(reading.outputs.speech, at_limit))
    failure: list[FingerEyeError] = []

    def listen(event: ReadingEvent) -> None:
        nonlocal presented
        if event.kind is EventKind.WORD:
            presented += 1
            if not args.json:
                sys.stdout.write(f"{to_unicode(event.state.cells)}  {event.state.word}\n")
                sys.stdout.flush()
        elif event.kind is EventKind.END:
            done.set()
        elif event.kind is EventKind.ERROR and not event.state.playing:
            # The page or the camera (bad input), or the glove stopping (a safety stop).
            stopped = event.state.tracking is Tracking.STOPPED
            code = ExitCode.SAFETY_STOP if stopped else ExitCode.BAD_INPUT
            failure.append(FingerEyeError(event.detail, code))
            done.set()

    backend.subscribe(listen)
    stop = threading.Event()
    worker = threading.Thread(target=backend.run, args=(stop,), name="reading", daemon=True)
    try:
        backend.load()
        if failure:
            reading.outputs.speech.speak(str(failure[0]))  # the one sentence, heard
            raise failure[0]
        worker.start()
        backend.start()
        done.wait(args.seconds)
    finally:
        stop.set()
        if worker.is_alive():
            worker.join(10.0)
        words_on_page = backend.state().word_count
        glove = reading.outputs.glove_name
        reading.close()  # every electrode at zero, whatever happened
    if failure:
        raise failure[0]
    if args.json:
        emit_json(
            {
                "page": session.page,
                "reading": sources.reading,
                "words_on_page": words_on_page,
                "words_presented": presented,
                "glove": glove,
                "limit_reached": limit_reached.is_set(),
            }
        )
    return ExitCode.OK


def _demo_profile(args: argparse.Namespace) -> TuiProfile:
    """The stored profile (--profile) or the demo's own, with --wpm, --grade and --no-speech."""
    from app.reading.profiles import TuiProfile

    if args.profile:
        from app import paths
        from app.reading.store_profiles import StoreProfiles

        store = StoreProfiles(paths.database_path())
        try:
            profile = store.get(args.profile)  # BadInput for an unknown name
        finally:
            store.close()
    else:
        profile = TuiProfile("demo", output_mode=ReadingMode.BOTH)
    wpm = args.wpm or (profile.reading_speed_wpm if args.profile else 60)
    changes: dict[str, object] = {"reading_speed_wpm": wpm}
    if not args.profile:
        changes["speech_rate_wpm"] = max(120, min(450, wpm * 2))
    if args.grade:
        changes["braille_grade"] = args.grade
    if args.no_speech:
        changes["output_mode"] = ReadingMode.BRAILLE
    return profile.replace(**changes)
