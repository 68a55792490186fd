"""`fingereye sessions calibrate` and `fingereye sessions recognition`: the clinician's runs.

With ``--simulated`` the simulated participant both feels and answers (a dry run to learn the
procedure, or to check a set-up); its results are shown but never stored in a user's record.
On the glove (the board simulator unless ``--bus N`` names the I2C bus of a real one) answers are
typed on the keyboard, one per line; the end of input answers "stop". A whole-cell calibration of
a user with a profile also goes into the profile (a clinician change, audited), and the profile's
intensity is then kept between the new threshold and comfort maximum.
"""

from __future__ import annotations

import argparse
import random
import sqlite3
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any

from app import paths
from app.errors import BadInput, ExitCode
from app.output import emit_json, say
from app.sessions.calibration import (
    calibrate,
    clamp_to_calibration,
    latest_calibrations,
    store_calibration,
)
from app.sessions.recognition import run_recognition_test, store_recognition
from app.sessions.simulated import SimulatedParticipant
from app.sessions.stimulator import AnswerSource, KeyboardAnswers, Stimulator
from profiles.model import Profile
from profiles.store import ProfileStore, Role

if TYPE_CHECKING:
    _SubParsers = argparse._SubParsersAction[argparse.ArgumentParser]


def register_trials(inner: _SubParsers, pin_arg: Callable[[argparse.ArgumentParser], None]) -> None:
    q = inner.add_parser("calibrate", help="find a user's perception threshold and comfort max")
    q.add_argument("--user", required=True)
    q.add_argument("--ceiling-ma", type=float, required=True, help="the safe ceiling, mA (≤ 10)")
    q.add_argument("--electrode", type=int, metavar="DOT", help="one electrode (dot 1-8)")
    q.add_argument("--method", choices=["staircase", "bisection"], default="staircase")
    _source_args(q)
    pin_arg(q)
    q.set_defaults(handler=run_calibrate)

    q = inner.add_parser("recognition", help="a braille-recognition test: letters or words")
    q.add_argument("--user", required=True)
    q.add_argument("--kind", choices=["letters", "words"], default="letters")
    q.add_argument("--count", type=int, default=20, help="trials")
    q.add_argument("--intensity-ma", type=float, help="stimulation current for the test")
    q.add_argument("--session", type=int, metavar="ID", help="link the test to this session")
    _source_args(q)
    pin_arg(q)
    q.set_defaults(handler=run_recognition)


def _source_args(q: argparse.ArgumentParser) -> None:
    q.add_argument(
        "--simulated", action="store_true", help="a simulated participant (nothing is stored)"
    )
    q.add_argument("--seed", type=int, default=0, help="the simulated participant's seed")
    q.add_argument(
        "--bus", type=int, metavar="N", help="the glove on I2C bus N (default: the simulator)"
    )
    q.add_argument("--json", action="store_true", help="print one JSON document")


def prompt(text: str) -> None:
    """A question for the participant: on stderr, so ``--json`` keeps stdout to one document
    (a screen reader reads the terminal; the clinician reads it out where there is none)."""
    sys.stderr.write(text + "\n")
    sys.stderr.flush()


def _read_answer() -> str:
    # The end of input must stop the run (and the current), never loop or count as an answer.
    return sys.stdin.readline() or "stop"


@contextmanager
def _sources(
    args: argparse.Namespace, ceiling_ma: float
) -> Iterator[tuple[Stimulator, AnswerSource]]:
    """The participant: simulated, or the glove (through its driver) and the keyboard."""
    if args.simulated:
        p = SimulatedParticipant(seed=args.seed)
        yield p, p
        return
    from app.commands.glove import glove_service_address
    from app.sessions.glove_stimulator import GloveStimulator

    profile = _profile(args.user)
    glove = GloveStimulator.open(
        ceiling_ma,
        args.bus,
        None if profile is None else profile.phase_width_us,
        None if profile is None else profile.pulse_rate_hz,
        service=glove_service_address(args.bus),
        user=None if profile is None else profile.name,
    )
    try:
        yield glove, KeyboardAnswers(_read_answer, prompt)
    finally:
        glove.close()  # every output at zero, whatever happened


def _profile(user: str) -> Profile | None:
    """The user's profile, for the waveform they read with (None: the driver's default)."""
    with ProfileStore.open(paths.database_path()) as store:
        return store.get(user) if store.exists(user) else None


def _profile_store(conn: sqlite3.Connection, user: str) -> ProfileStore | None:
    store = ProfileStore(conn)
    return store if store.exists(user) else None


def _into_profile(
    profiles: ProfileStore | None, conn: sqlite3.Connection, user: str, fields: dict[str, float]
) -> dict[str, Any] | None:
    """Write the calibration into the user's profile, intensity clamped between the two."""
    if profiles is None:
        return None
    old = profiles.get(user)
    intensity_ma = round(clamp_to_calibration(conn, user, old.intensity_ma), 3)
    new = profiles.update(user, {**fields, "intensity_ma": intensity_ma}, role=Role.CLINICIAN)
    return {
        "name": new.name,
        "intensity_ma": new.intensity_ma,
        "previous_intensity_ma": old.intensity_ma,
        "perception_threshold_ma": new.perception_threshold_ma,
        "comfort_max_ma": new.comfort_max_ma,
    }


def run_calibrate(args: argparse.Namespace) -> ExitCode:
    from app.commands.sessions import _clinician

    store, access = _clinician(args)
    if not 0 < args.ceiling_ma <= 10:
        raise BadInput("--ceiling-ma must be above 0 and at most 10 mA")
    if args.electrode is not None and not 1 <= args.electrode <= 8:
        raise BadInput("--electrode is a dot number 1-8")
    ceiling_ma = args.ceiling_ma
    profiles = None if args.simulated else _profile_store(store.conn, args.user)
    if profiles is not None and args.electrode is None:
        # The profile's comfort maximum may not pass the clinician's maximum intensity in it.
        ceiling_ma = min(ceiling_ma, profiles.get(args.user).max_intensity_ma)
    with _sources(args, ceiling_ma) as (stimulator, answers):
        result = calibrate(stimulator, answers, ceiling_ma, args.electrode, args.method)
    stored = profile = None
    if not args.simulated:
        stored = store_calibration(store.conn, args.user, result, access)
        if args.electrode is None:  # the profile keeps the whole cell's limits
            profile = _into_profile(profiles, store.conn, args.user, result.as_profile_fields())
    doc = {
        "user": args.user,
        "electrode": result.electrode,
        "method": result.method,
        **result.as_profile_fields(),
        "converged": result.converged,
        "trials": len(result.trials),
        "ceiling_ma": ceiling_ma,
        "simulated": args.simulated,
        "calibration_id": stored,
        "profile": profile,
    }
    if args.json:
        emit_json(doc)
    else:
        where = "whole cell" if result.electrode is None else f"dot {result.electrode}"
        say(
            # The values as stored (rounded to 0.001 mA), so the lines below agree with them.
            f"{args.user}, {where}: threshold {doc['perception_threshold_ma']:g} mA, comfort max "
            f"{doc['comfort_max_ma']:g} mA ({len(result.trials)} trials, {result.method})"
            + (" — simulated, not stored" if args.simulated else "")
        )
        if profile is not None:
            say(
                f"Profile {profile['name']} updated; its intensity is now"
                f" {profile['intensity_ma']:g} mA (was {profile['previous_intensity_ma']:g})."
            )
    return ExitCode.OK


def _test_intensity_ma(
    args: argparse.Namespace, conn: sqlite3.Connection, stimulator: Stimulator | None
) -> float:
    """The test's current: as given (kept within the user's calibration), else mid-range."""
    if isinstance(stimulator, SimulatedParticipant):
        mid = (stimulator.threshold_ma + stimulator.comfort_max_ma) / 2
        return args.intensity_ma if args.intensity_ma is not None else mid
    cal = latest_calibrations(conn, args.user).get(None)
    if args.intensity_ma is not None:
        return clamp_to_calibration(conn, args.user, args.intensity_ma)
    if cal is None:
        raise BadInput(f"{args.user} is not calibrated: give --intensity-ma or calibrate first")
    return (cal["perception_threshold_ma"] + cal["comfort_max_ma"]) / 2


def run_recognition(args: argparse.Namespace) -> ExitCode:
    from app.commands.sessions import _clinician

    store, _access = _clinician(args)
    if not 1 <= args.count <= 500:
        raise BadInput("--count must be 1-500")
    if args.session is not None:
        store.summary(args.session)  # raises for a session that does not exist
    if args.intensity_ma is not None and not 0 < args.intensity_ma <= 10:
        raise BadInput("--intensity-ma must be above 0 and at most 10 mA")
    # On the glove the test's current is also the driver's ceiling: nothing stronger can flow.
    glove_ma = None if args.simulated else _test_intensity_ma(args, store.conn, None)
    with _sources(args, glove_ma or 10.0) as (stimulator, answers):
        intensity_ma = (
            glove_ma if glove_ma is not None else _test_intensity_ma(args, store.conn, stimulator)
        )
        result = run_recognition_test(
            stimulator, answers, args.kind, args.count, random.Random(), intensity_ma=intensity_ma
        )
    test_id = None
    if not args.simulated:
        test_id = store_recognition(store.conn, args.user, result, args.session)
    doc = {"user": args.user, **result.as_json(), "simulated": args.simulated, "test_id": test_id}
    if args.json:
        emit_json(doc)
    else:
        mean = result.mean_response_s
        say(
            f"{args.user}: {100 * result.accuracy:.0f} % of {len(result.trials)} {args.kind}"
            f" right, mean response {mean:.2f} s"
            + (" — simulated, not stored" if args.simulated else "")
        )
        for shown, row in sorted(result.confusion().items()):
            wrong = {k: v for k, v in row.items() if k != shown}
            if wrong:
                say(f"  {shown} read as " + ", ".join(f"{k!r} ×{v}" for k, v in wrong.items()))
    return ExitCode.OK
