"""`fingereye voice --wav FILE`: the voice commands heard in a recording."""

from __future__ import annotations

import argparse

import numpy as np

from app.errors import BadInput, ExitCode, MissingDependency
from app.output import emit_json, say


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("voice", help="decode the voice commands in a recording")
    p.add_argument(
        "--wav", metavar="FILE", required=True,
        help="a WAV file (any rate, mono or stereo) or .raw (16 kHz signed 16-bit mono)",
    )  # fmt: skip
    p.add_argument(
        "--answers", action="store_true",
        help="decode as while a yes/no question waits (also hear yes, no, cancel)",
    )  # fmt: skip
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(handler=run)


def load_recording(path: str) -> np.ndarray:
    """A recording as 16 kHz mono int16 (resampled with soxr when needed)."""
    from drivers.audio_in import RecordingError, read_recording

    try:
        return read_recording(path)
    except RecordingError as exc:
        raise BadInput(str(exc)) from exc


def run(args: argparse.Namespace) -> ExitCode:
    samples = load_recording(args.wav)
    from app.voice.recognizer import CommandRecognizer, VoiceError, decode_audio

    try:
        recognizer = CommandRecognizer()
    except VoiceError as exc:
        raise MissingDependency(str(exc)) from exc
    heard = decode_audio(samples, recognizer, answers=args.answers)
    if args.json:
        emit_json({"commands": [h.as_json() for h in heard]})
    elif not heard:
        say("No commands heard.")
    else:
        for h in heard:
            say(f"{h.start_s:6.2f}-{h.end_s:6.2f} s  {h.text!r} → {h.action.action}")
    return ExitCode.OK
