"""`fingereye follow`: the words under the fingertip camera, as they are reached.

    fingereye follow (--camera N | --video FILE | --folder DIR | --simulate PAGE) [--page IMAGE]
                     [--json] [--mode braille|audio|both]

The page is read once (the whole-page shot: --page, the simulated page, or else the first usable
frame of the source); then every frame is located on it and the events stream out: one JSON
object per line with --json (JSON Lines, ending with a "summary" object), plain lines otherwise.
With --mode the events also go to the presenter (braille on the glove — the simulator unless
--bus — and speech); with --dry-run, ``PrintPresenter`` only says what would be presented.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Protocol, TextIO

from app.commands.read import add_engine_options, engine_name
from app.errors import BadInput, ExitCode, UsageError
from app.languages import add_lang_argument, checked, ocr_languages
from app.output import emit_json, say, warn
from app.reading.page import FollowPage, FrameSources, PageBraille, PageUnreadable, open_page
from drivers.camera.simulated import SimulatedCamera
from drivers.cells import Cell, to_unicode
from profiles import languages
from vision.follow import WORD, Follower, FollowEvent, FollowSettings
from vision.page_model import WordOcrWorker

if TYPE_CHECKING:
    from app.presenter.follow import LivePresenter
    from app.reading.outputs import Outputs
    from drivers.braille_out.base import BrailleOutput

CUE_WORDS = {
    "line_end": "end of line",
    "next_line": "next line",
    "line_jump": "moved to another line",
    "drift_above": "drifting above the line",
    "drift_below": "drifting below the line",
    "on_line": "back on the line",
    "lost": "tracking lost",
    "recovered": "tracking recovered",
}


class Presenter(Protocol):
    """What `follow` needs from the presenter."""

    def present_word(self, text: str, line: int, cells: Sequence[Cell] | None = None) -> None: ...

    def present_cue(self, kind: str, line: int | None) -> None: ...


class PrintPresenter:
    """Says what would be presented (``--dry-run``)."""

    def __init__(self, mode: str, stream: TextIO | None = None) -> None:
        self.mode = mode
        self.stream = stream or sys.stdout

    def present_word(self, text: str, line: int, cells: Sequence[Cell] | None = None) -> None:
        braille = f" {to_unicode(cells)}" if cells else ""
        self.stream.write(
            f"would present ({self.mode}): word {text!r}{braille} on line {line + 1}\n"
        )
        self.stream.flush()

    def present_cue(self, kind: str, line: int | None) -> None:
        self.stream.write(f"would present ({self.mode}): cue {CUE_WORDS.get(kind, kind)}\n")
        self.stream.flush()


def present_events(
    events: Iterable[FollowEvent], presenter: Presenter, braille: PageBraille | None = None
) -> int:
    """Feed follow events to a presenter; returns how many were presented.

    With the page's ``braille``, each word goes with the cells it has in its line (looked up by
    ``word_id``; a word re-read up close to another text is translated alone).
    """
    n = 0
    for event in events:
        if event.kind == WORD and event.text is not None:
            cells = None
            if braille is not None and event.word_id is not None and event.source != "close_view":
                cells = braille.cells(event.word_id)
            presenter.present_word(event.text, event.line if event.line is not None else 0, cells)
        else:
            presenter.present_cue(event.kind, event.line)
        n += 1
    return n


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("follow", help="stream the words under the fingertip camera")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--camera", type=int, metavar="N", help="live camera N (USB/V4L2, Pi camera)")
    src.add_argument("--video", metavar="FILE", help="a recorded fingertip video")
    src.add_argument("--folder", metavar="DIR", help="a folder of fingertip frames")
    src.add_argument("--simulate", metavar="PAGE", help="simulated fingertip camera over PAGE")
    p.add_argument("--page", metavar="IMAGE", help="whole-page shot (default: the first frame)")
    p.add_argument("--mode", choices=["braille", "audio", "both"], help="also present the events")
    p.add_argument(
        "--dry-run", action="store_true", help="with --mode: print what would be presented"
    )
    p.add_argument(
        "--bus", type=int, metavar="N", help="the glove on I2C bus N (default: simulator)"
    )
    p.add_argument(
        "--profile", metavar="NAME",
        help="with --mode: the glove uses this stored profile's limits, intensity and gains",
    )  # fmt: skip
    p.add_argument("--wpm", type=float, default=120.0, help="simulated reading speed")
    p.add_argument("--frame-size", default="320x240", help="simulated frame size, WxH")
    p.add_argument("--max-lines", type=int, default=0, help="simulate only the first N lines")
    p.add_argument("--realtime", action="store_true", help="pace simulated frames at 30 fps")
    p.add_argument("--no-close-ocr", action="store_true", help="never re-read unsure words")
    add_lang_argument(p)
    p.add_argument("--json", action="store_true", help="events as JSON lines")
    add_engine_options(p)
    p.set_defaults(handler=run)


def parse_frame_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError as exc:
        raise BadInput(f"frame size {text!r} is not WIDTHxHEIGHT, e.g. 320x240") from exc
    if not (64 <= w <= 1920 and 48 <= h <= 1080):
        raise BadInput(f"frame size {text} is outside 64x48-1920x1080")
    return w, h


def run(args: argparse.Namespace) -> ExitCode:
    if not 20 <= args.wpm <= 400:
        raise BadInput(f"reading speed {args.wpm:g} wpm is outside 20-400")
    for flag in ("simulate", "video", "page"):
        value = getattr(args, flag)
        if value and not Path(value).is_file():
            raise BadInput(f"no such file: {value}")
    if args.folder and not Path(args.folder).is_dir():
        raise BadInput(f"no such folder: {args.folder}")
    frame_size = parse_frame_size(args.frame_size)
    if args.lang == languages.AUTO:
        raise UsageError("follow needs the page's language (--lang de); auto is for read")
    ocr = ocr_languages(checked(args.lang))
    args.ocr = ocr
    if ocr.notice:
        warn(ocr.notice)
    if args.profile and args.mode and not args.dry_run:
        from app.commands.glove import profile_stimulation

        profile_stimulation(args.profile)  # an unknown profile fails before anything opens
    try:
        page = _open(args, frame_size)
    except PageUnreadable as exc:
        raise BadInput(f"cannot follow this page: {exc}") from exc
    source, model = page.source, page.model
    reader = None if args.no_close_ocr else WordOcrWorker(engine_name(args), lang=ocr.tesseract)
    try:
        presenter = _presenter_for(args) if args.mode else None
    except BaseException:
        source.close()
        if reader is not None:
            reader.close()
        raise
    follower = Follower(model, FollowSettings(), word_reader=reader)
    words = 0
    t0 = time.perf_counter()
    try:
        for frame in source.frames():
            events = follower.process(frame.image, frame.t_s, frame.index)
            for event in events:
                words += event.kind == WORD
                if args.json:
                    emit_json(event.as_json())
                else:
                    say(_describe(event))
            if presenter is not None:
                present_events(events, presenter, page.braille)
    finally:
        source.close()
        if reader is not None:
            reader.close()
        close = getattr(presenter, "close", None)
        if close is not None:
            close()
    stats = follower.stats
    summary = {
        "event": "summary",
        "frames": stats.frames,
        "located": stats.located,
        "dropped": stats.dropped,
        "words": words,
        "close_view_reads": stats.close_view_reads,
        "seconds": round(time.perf_counter() - t0, 2),
    }
    if args.json:
        emit_json(summary)
    else:
        say(f"{words} words from {stats.frames} frames ({stats.located} located).")
    return ExitCode.OK


def _presenter_for(args: argparse.Namespace) -> Presenter:
    """The real presenter on the app's outputs (the glove — simulated unless --bus — with the
    profile's limits, speech, a BrlAPI display when brltty runs); --dry-run prints."""
    if args.dry_run:
        return PrintPresenter(args.mode, sys.stderr if args.json else sys.stdout)
    from app.commands.glove import open_glove
    from app.presenter import PresenterSettings
    from app.presenter.follow import LivePresenter
    from app.reading.outputs import open_outputs, open_speech

    glove = open_glove(args.bus, args.profile)  # the profile's limits and electrode gains
    reader = languages.primary(checked(getattr(args, "lang", None)))
    outputs = open_outputs(glove, open_speech(args.mode != "braille"), bus=args.bus, mode=args.mode)
    settings = PresenterSettings(
        mode=args.mode,
        reading_speed_wpm=int(args.wpm),
        language=reader.code,
        speech_voice=reader.voice,
    )
    live = _FollowOutputs(outputs, LivePresenter(outputs.braille, outputs.speech, settings, False))
    return live


class _FollowOutputs:
    """The live presenter and the outputs it presents on, closed together."""

    def __init__(self, outputs: Outputs, live: LivePresenter) -> None:
        self.outputs, self.live = outputs, live
        for listener in outputs.listeners:
            live.presenter.add_listener(listener)
        if outputs.display is not None:
            outputs.display.start_keys(live.presenter.command)

    @property
    def braille(self) -> BrailleOutput:
        """The braille output words are paced on (the glove)."""
        return self.outputs.braille

    def present_word(self, text: str, line: int, cells: Sequence[Cell] | None = None) -> None:
        self.live.present_word(text, line, cells)

    def present_cue(self, kind: str, line: int | None) -> None:
        self.live.present_cue(kind, line)

    def close(self) -> None:
        try:
            self.live.close()
        finally:
            self.outputs.close()


def _open(args: argparse.Namespace, frame_size: tuple[int, int]) -> FollowPage:
    """The frame source and its page, as the reading engine opens them."""
    from app.braille import BrailleTranslator

    reader = languages.primary(checked(getattr(args, "lang", None)))

    sources = FrameSources(
        page=Path(args.simulate or args.page) if (args.simulate or args.page) else None,
        camera=args.camera,
        video=Path(args.video) if args.video else None,
        folder=Path(args.folder) if args.folder else None,
        frame_size=frame_size,
        max_lines=args.max_lines,
    )
    translator = BrailleTranslator(language=reader.code)
    page = open_page(sources, translator, args.wpm, engine=engine_name(args), lang=_ocr_lang(args))
    if isinstance(page.source, SimulatedCamera):
        page.source.realtime = args.realtime
    return page


def _describe(event: FollowEvent) -> str:
    if event.kind == WORD:
        where = f"line {event.line + 1}" if event.line is not None else ""
        extra = ", re-read up close" if event.source == "close_view" else ""
        return f"{event.t_s:7.2f}s  {event.text}  ({where}{extra})"
    return f"{event.t_s:7.2f}s  [{CUE_WORDS.get(event.kind, event.kind)}]"


def _ocr_lang(args: argparse.Namespace) -> str:
    """Tesseract's languages for this run (set by ``run``; English when called without it)."""
    ocr = getattr(args, "ocr", None)
    return ocr.tesseract if ocr is not None else "eng"
