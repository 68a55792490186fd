"""`fingereye voice --wav FILE`: the voice commands heard in a recording;
`fingereye voice enroll --user NAME`: the reader's own voice for the commands (templates)."""

from __future__ import annotations

import argparse

import numpy as np

from app.errors import BadInput, ExitCode, MissingDependency, UsageError
from app.output import emit_json, say


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("voice", help="decode the voice commands in a recording; enroll a voice")
    p.add_argument(
        "--wav", metavar="FILE",
        help="a WAV file (any rate, mono or stereo) or .raw (16 kHz signed 16-bit mono)",
    )  # fmt: skip
    p.add_argument(
        "--answers", action="store_true",
        help="decode as while a yes/no question waits (also hear yes, no, cancel)",
    )  # fmt: skip
    p.add_argument(
        "--user", metavar="NAME",
        help="check the decoder with this profile's enrolled voice (fingereye voice enroll)",
    )  # fmt: skip
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(handler=run)
    inner: argparse._SubParsersAction[argparse.ArgumentParser] = p.add_subparsers(
        dest="action", metavar="ACTION", parser_class=type(p)
    )
    q = inner.add_parser(
        "enroll",
        help="say each command a few times (spoken prompts); stored in the profile",
        description="say each command a few times (spoken prompts); stored in the profile",
    )
    q.add_argument("--user", metavar="NAME", required=True, help="the profile to enroll")
    q.add_argument(
        "--wav-dir", metavar="DIR",
        help="take the recordings from DIR/PHRASE/*.wav (sorted) instead of the microphone",
    )  # fmt: skip
    q.add_argument(
        "--phrases", metavar="LIST",
        help="comma-separated commands to enroll (default: the 26 single-word commands)",
    )  # fmt: skip
    q.add_argument("--takes", type=int, default=3, help="takes of each phrase (1-10; 3)")
    q.add_argument("--no-speech", action="store_true", help="print the prompts only")
    q.add_argument("--json", action="store_true", help="print one JSON document")
    q.set_defaults(handler=run_enroll)


def load_recording(path: str) -> np.ndarray:
    """A recording as 16 kHz mono int16 (resampled with soxr when needed)."""
    from drivers.audio_in import RecordingError, read_recording

    try:
        return read_recording(path)
    except RecordingError as exc:
        raise BadInput(str(exc)) from exc


def run(args: argparse.Namespace) -> ExitCode:
    if not args.wav:
        raise UsageError("voice: --wav FILE is needed (or: fingereye voice enroll --user NAME)")
    samples = load_recording(args.wav)
    from app.voice.recognizer import CommandRecognizer, VoiceError, decode_audio

    try:
        recognizer = CommandRecognizer()
    except VoiceError as exc:
        raise MissingDependency(str(exc)) from exc
    decoder: CommandRecognizer = recognizer
    if args.user:
        from app import paths
        from app.voice.enroll import with_enrolled_voice

        name = _profile_name(args.user)
        # the decoder's one use of the recogniser is decode(): the checked one stands in
        decoder = with_enrolled_voice(recognizer, paths.database_path(), name)
        if decoder is recognizer:
            raise BadInput(f"profile {name} has no enrolled voice (fingereye voice enroll)")
    heard = decode_audio(samples, decoder, answers=args.answers)
    if args.json:
        emit_json({"commands": [h.as_json() for h in heard]})
    elif not heard:
        say("No commands heard.")
    else:
        for h in heard:
            say(f"{h.start_s:6.2f}-{h.end_s:6.2f} s  {h.text!r} → {h.action.action}")
    return ExitCode.OK


def _profile_name(user: str) -> str:
    """The stored spelling of a profile's name (raises ProfileNotFound for no such profile)."""
    from app import paths
    from profiles.errors import ProfileNotFound
    from profiles.store import ProfileStore

    with ProfileStore.open(paths.database_path()) as profiles:
        if not profiles.exists(user):
            raise ProfileNotFound(f"no profile named {user!r}")
        return profiles.get(user).name


def run_enroll(args: argparse.Namespace) -> ExitCode:
    from pathlib import Path

    from app import paths
    from app.voice import enroll
    from profiles.voice_templates import VoiceTemplateStore

    if not 1 <= args.takes <= 10:
        raise UsageError("voice enroll: --takes is 1-10")
    phrases = (
        [p.strip() for p in args.phrases.split(",") if p.strip()]
        if args.phrases
        else list(enroll.ENROLL_PHRASES)
    )
    try:
        enroll.check_phrases(phrases)
    except enroll.EnrollError as exc:
        raise UsageError(f"voice enroll: {exc}") from exc
    name = _profile_name(args.user)
    speech = _prompt_speech(args)
    lines: list[str] = []

    def prompt(text: str) -> None:
        lines.append(text)
        if not args.json:
            say(text)
        if speech is not None:
            speech.speak(text, interrupt=True)
            speech.wait(10.0)  # the microphone must not hear the prompt

    record = _from_dir(Path(args.wav_dir)) if args.wav_dir else _from_microphone()
    try:
        takes = enroll.enroll(phrases, record, prompt, takes=args.takes)
    except enroll.EnrollError as exc:
        raise BadInput(f"voice enroll: {exc}") from exc
    recognised, of = enroll.self_check(takes)
    with VoiceTemplateStore.open(paths.database_path()) as store:
        stored = store.replace(name, [(t.phrase, t.mel) for t in takes])
    from app.i18n import _

    done = _("Voice enrolled: {stored} takes; {recognised} of {of} recognised by the others.")
    prompt(done.format(stored=stored, recognised=recognised, of=of))
    if args.json:
        emit_json(
            {
                "user": name,
                "phrases": phrases,
                "takes": stored,
                "self_check": {"recognised": recognised, "of": of},
                "prompts": lines,
            }
        )
    return ExitCode.OK


def _prompt_speech(args: argparse.Namespace):  # type: ignore[no-untyped-def]
    if args.no_speech:
        return None
    from app.reading.outputs import open_speech

    return open_speech(True)


def _from_dir(folder):  # type: ignore[no-untyped-def]
    """Take k of a phrase is the k-th WAV (sorted) in FOLDER/PHRASE/."""

    def record(phrase: str, take: int, attempt: int) -> np.ndarray:
        files = sorted((folder / phrase).glob("*.wav"))
        if attempt > 1 or take > len(files):
            raise BadInput(f"voice enroll: no recording for {phrase!r} take {take} in {folder}")
        return load_recording(str(files[take - 1]))

    return record


def _from_microphone():  # type: ignore[no-untyped-def]
    """Each take: up to 5 s from the microphone, until the utterance ends."""
    from app.voice.endpoint import Endpointer, SpeechEnded
    from drivers.audio_in import NullSource, open_source

    source = open_source()
    if isinstance(source, NullSource):
        raise MissingDependency("voice enroll: no microphone (or use --wav-dir DIR)")

    def record(phrase: str, take: int, attempt: int) -> np.ndarray:
        ep = Endpointer()
        blocks: list[np.ndarray] = []
        source.start()
        try:
            while sum(len(b) for b in blocks) < 5 * 16000:
                block = source.read(0.5)
                if block is None:
                    continue
                blocks.append(block)
                if any(isinstance(e, SpeechEnded) for e in ep.push(block)):
                    break
        finally:
            source.close()
        return np.concatenate(blocks) if blocks else np.zeros(0, np.int16)

    return record
