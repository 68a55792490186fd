"""`fingereye tui`: the accessible full-screen app, or its line-by-line twin with --plain."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from app.errors import BadInput, ExitCode, UsageError

if TYPE_CHECKING:
    from app.reading.engine import ReadingSources


def add_interface_options(p: argparse.ArgumentParser, no_speech: bool = True) -> None:
    src = p.add_mutually_exclusive_group()
    src.add_argument("--camera", type=int, metavar="N", help="follow the finger on live camera N")
    src.add_argument("--video", type=Path, metavar="FILE", help="follow a recorded fingertip video")
    src.add_argument("--folder", type=Path, metavar="DIR", help="follow a folder of frames")
    src.add_argument(
        "--read-to-me",
        action="store_true",
        help="no finger: the page is read aloud or brailled at the profile's speed",
    )
    p.add_argument(
        "--page",
        type=Path,
        metavar="IMAGE",
        help="the page (default: the bundled sample; with a camera: its first whole-page shot)",
    )
    p.add_argument("--profile", metavar="NAME", help="read with this user's profile")
    p.add_argument(
        "--plain",
        action="store_true",
        help="line-by-line mode for screen readers and braille displays (no full-screen redraws)",
    )
    p.add_argument(
        "--no-self-voicing",
        action="store_true",
        help="do not speak the interface (for users of their own screen reader)",
    )
    if no_speech:
        p.add_argument("--no-speech", action="store_true", help="no speech at all")
    p.add_argument(
        "--bus", type=int, metavar="N", help="the glove on I2C bus N (default: the simulator)"
    )
    p.add_argument("--user", help="whose session log the reading goes to (default: the profile)")
    p.add_argument(
        "--comfort-minutes",
        type=float,
        metavar="N",
        help="ask for a comfort rating every N minutes while reading (default 10; 0: never)",
    )
    p.add_argument(
        "--no-voice", action="store_true", help="no voice control (the microphone stays off)"
    )
    p.add_argument(
        "--always-listening",
        action="store_true",
        help="act on every spoken command, not only after the push-to-talk key F8",
    )
    p.add_argument(
        "--speech-log",
        type=Path,
        metavar="FILE",
        help="write everything the app says to FILE, one JSON line per utterance with its time",
    )
    p.add_argument(
        "--speech-wav",
        type=Path,
        metavar="DIR",
        help="also write everything the app says as WAV files in DIR (espeak-ng), to check by ear",
    )
    # benchmarks and tests: a recording played in real time as the microphone
    p.add_argument("--microphone-wav", type=Path, help=argparse.SUPPRESS)
    p.add_argument("--braille-log", type=Path, help=argparse.SUPPRESS)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("tui", help="the accessible reading app (keyboard and speech)")
    add_interface_options(p)
    p.set_defaults(handler=run)


def is_terminal() -> bool:
    return sys.stdin.isatty() and sys.stdout.isatty()


def run(args: argparse.Namespace) -> ExitCode:
    if not args.plain and not is_terminal():
        raise UsageError("the full-screen app needs a terminal: use `fingereye tui --plain`")
    return run_interface(args)


def reading_sources(args: argparse.Namespace, speech: bool = True) -> ReadingSources:
    """What the reading engine reads from, from the interface options."""
    from app.reading.engine import FOLLOW, READ_TO_ME, ReadingSources
    from app.reading.page import FrameSources

    for path in (args.page, args.video):
        if path is not None and not Path(path).is_file():
            raise BadInput(f"no such file: {path}")
    if args.folder is not None and not Path(args.folder).is_dir():
        raise BadInput(f"no such folder: {args.folder}")
    frames = FrameSources(page=args.page, camera=args.camera, video=args.video, folder=args.folder)
    return ReadingSources(
        frames,
        reading=READ_TO_ME if args.read_to_me else FOLLOW,
        bus=args.bus,
        speech=speech,
        speech_log=args.speech_log,
        speech_wav=getattr(args, "speech_wav", None),
        braille_log=args.braille_log,
        user=getattr(args, "user", None),
        language=language_option(args),
    )


def language_option(args: argparse.Namespace) -> str | None:
    """The ``--lang`` of this run (demo), checked; None keeps the profile's."""
    value = getattr(args, "lang", None)
    if value is None:
        return None
    from app.languages import checked

    return checked(value)  # auto: the page's language is detected when it is loaded


def run_interface(args: argparse.Namespace) -> ExitCode:
    """Start the TUI (or the plain mode) on the default seams; returns when the user quits."""
    from app.commands.glove import start_glove_service

    if args.comfort_minutes is not None and args.comfort_minutes < 0:
        raise BadInput("--comfort-minutes must be 0 (never) or more")
    # First: the glove service (its own process) starts on the other core while this one
    # loads Textual and the engine, instead of after them (issue 12: start to first prompt).
    start_glove_service(args.bus)
    # Imported here so `fingereye --help` and the other commands do not pay for Textual.
    from app.reading.assemble import default_seams

    seams = default_seams(
        sources=reading_sources(args, speech=not args.no_speech),
        grade=getattr(args, "grade", None),
        reading_speed_wpm=getattr(args, "wpm", None),
        user=args.user,
        comfort_minutes=args.comfort_minutes,
        profile_name=args.profile,  # unknown: a one-line error, before the screen is taken
        voice=not args.no_voice,
        always_listening=args.always_listening,
        microphone_wav=args.microphone_wav,
        speech_wav=args.speech_wav,
        language=language_option(args),
    )
    try:
        if args.plain:
            from app.plain.app import PlainApp

            plain = PlainApp(
                seams.backend,
                seams.profiles,
                seams.pin_check,
                seams.speech,
                profile_name=args.profile,
                self_voicing=not args.no_self_voicing,
                voice=seams.voice,
            )
            return ExitCode(plain.run(sys.stdin, sys.stdout))
        from app.tui.app import FingerEyeApp

        app = FingerEyeApp(
            seams.backend,
            seams.profiles,
            seams.pin_check,
            seams.speech,
            profile_name=args.profile,
            self_voicing=not args.no_self_voicing,
            voice=seams.voice,
        )
        code = app.run()
        return ExitCode(code or 0)
    finally:
        seams.close()
