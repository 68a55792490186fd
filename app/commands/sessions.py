"""`fingereye sessions`: the clinician's view of the session log (PIN required).

list | show | export | report, adverse events found after a session, sync to the study server,
and the clinician settings: pin, limits, audit.
"""

from __future__ import annotations

import argparse
import getpass
import sys
from typing import TYPE_CHECKING

from app import paths
from app.commands.sessions_trials import register_trials
from app.errors import BadInput, ExitCode, UsageError
from app.output import emit_json, say, writable_target
from app.sessions.access import ClinicianAccess
from app.sessions.errors import AccessDenied
from app.sessions.events import ADVERSE_KINDS, AdverseEvent
from app.sessions.limits import UsageLimits, load_limits, save_limits, warn_list
from app.sessions.repository.clinician import add_adverse_event
from app.sessions.schema import open_database
from app.sessions.store import SessionStore, Viewer, iso, parse_since
from drivers.files import shorten
from profiles.db import transaction

if TYPE_CHECKING:
    _SubParsers = argparse._SubParsersAction[argparse.ArgumentParser]


def register(sub: _SubParsers) -> None:
    p = sub.add_parser("sessions", help="clinician: session logs, exports, reports, limits")
    inner: _SubParsers = p.add_subparsers(
        dest="sessions_cmd", metavar="ACTION", parser_class=type(p)
    )

    def pin_arg(q: argparse.ArgumentParser) -> None:
        q.add_argument(
            "--pin-stdin",
            action="store_true",
            help="read the clinician PIN from stdin's first line",
        )

    q = inner.add_parser("list", help="list sessions")
    q.add_argument("--user", help="only this user's sessions")
    q.add_argument("--since", metavar="DATE", help="only sessions started on or after DATE")
    q.add_argument("--json", action="store_true", help="print one JSON document")
    pin_arg(q)
    q.set_defaults(handler=run_list)

    q = inner.add_parser("show", help="show one session")
    q.add_argument("session_id", type=int, metavar="ID")
    q.add_argument("--json", action="store_true", help="print one JSON document")
    pin_arg(q)
    q.set_defaults(handler=run_show)

    q = inner.add_parser("export", help="export sessions for analysis (CSV or JSON)")
    fmt = q.add_mutually_exclusive_group(required=True)
    fmt.add_argument("--csv", dest="format", action="store_const", const="csv")
    fmt.add_argument("--json", dest="format", action="store_const", const="json")
    q.add_argument("--out", required=True, metavar="FILE", help="file to write (mode 0600)")
    q.add_argument("--user", help="only this user's sessions")
    q.add_argument("--since", metavar="DATE", help="only sessions started on or after DATE")
    pin_arg(q)
    q.set_defaults(handler=run_export)

    q = inner.add_parser("report", help="an HTML report with plots across one user's sessions")
    q.add_argument("--user", required=True)
    q.add_argument("--out", required=True, metavar="FILE", help="report.html to write (0600)")
    q.add_argument("--json", action="store_true", help="print one JSON document")
    pin_arg(q)
    q.set_defaults(handler=run_report)

    q = inner.add_parser("pin", help="set or change the clinician PIN")
    q.add_argument(
        "--pin-stdin",
        action="store_true",
        help="read the current PIN (if one is set) and then the new one from stdin lines",
    )
    q.set_defaults(handler=run_pin)

    q = inner.add_parser("limits", help="show or set a user's prolonged-use limits")
    q.add_argument("--user", required=True)
    q.add_argument("--max-session-min", type=float, help="longest session, minutes")
    q.add_argument("--daily-min", type=float, help="most reading per day, minutes")
    q.add_argument("--warn-min", help="warn this many minutes ahead, comma-separated (5,1)")
    q.add_argument("--json", action="store_true", help="print one JSON document")
    pin_arg(q)
    q.set_defaults(handler=run_limits)

    q = inner.add_parser("adverse", help="record an adverse event noticed after a session")
    q.add_argument("session_id", type=int, metavar="ID")
    q.add_argument("--kind", required=True, choices=ADVERSE_KINDS)
    q.add_argument("--note", default="", help="what was seen or reported")
    q.add_argument("--json", action="store_true", help="print one JSON document")
    pin_arg(q)
    q.set_defaults(handler=run_adverse)

    register_trials(inner, pin_arg)

    q = inner.add_parser("sync", help="push new records to the study's PostgreSQL server")
    q.add_argument(
        "--to-file",
        metavar="PATH",
        help="file (mode 0600) holding the server's connection string; else $FINGEREYE_STUDY_DSN",
    )
    q.add_argument("--batch", type=int, default=20_000, metavar="ROWS", help="rows per batch")
    q.add_argument("--json", action="store_true", help="print one JSON document")
    pin_arg(q)
    q.set_defaults(handler=run_sync)

    q = inner.add_parser("audit", help="the trail of clinician changes")
    q.add_argument("--user", help="only changes about this user")
    q.add_argument("--json", action="store_true", help="print one JSON document")
    pin_arg(q)
    q.set_defaults(handler=run_audit)

    def no_action(_args: argparse.Namespace) -> int:
        p.print_help(sys.stderr)
        return ExitCode.USAGE

    p.set_defaults(handler=no_action)


# --- helpers ---------------------------------------------------------------------------------

MAX_LIMIT_MIN = 24 * 60


def _read_secret(args: argparse.Namespace, prompt: str) -> str:
    if getattr(args, "pin_stdin", False):
        line = sys.stdin.readline()
        if not line:
            raise UsageError("no PIN on stdin")
        return line.strip()
    if not sys.stdin.isatty():
        raise UsageError("give the clinician PIN on a terminal, or with --pin-stdin")
    return getpass.getpass(prompt).strip()


def _clinician(args: argparse.Namespace) -> tuple[SessionStore, ClinicianAccess]:
    conn = open_database(paths.database_path())
    access = ClinicianAccess(conn)
    if not access.has_pin():
        raise AccessDenied("no clinician PIN is set yet: set one with `fingereye sessions pin`")
    access.verify(_read_secret(args, "Clinician PIN: "))
    return SessionStore(conn, Viewer.clinician()), access


def _since(args: argparse.Namespace) -> float | None:
    if not getattr(args, "since", None):
        return None
    try:
        return parse_since(args.since)
    except ValueError as exc:
        raise BadInput(f"--since: {exc}") from exc


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")


def _minutes(seconds: float | None) -> str:
    return "–" if seconds is None else f"{seconds / 60:.1f} min"


# --- handlers --------------------------------------------------------------------------------


def run_list(args: argparse.Namespace) -> ExitCode:
    store, _ = _clinician(args)
    sessions = store.list_sessions(args.user, _since(args))
    if args.json:
        emit_json({"sessions": [s.as_json() for s in sessions]})
        return ExitCode.OK
    if not sessions:
        say("No sessions.")
    for s in sessions:
        wpm = "–" if s.reading_speed_wpm is None else f"{s.reading_speed_wpm:.0f} wpm"
        say(
            f"{s.id:>5}  {iso(s.started_unix_s)[:16].replace('T', ' ')}  {s.user:<12} "
            f"{_minutes(s.duration_s):>9}  {s.status:<11} {s.words_presented:>5} words  {wpm:>8}"
            f"  faults {s.faults}  stops {s.emergency_stops}  adverse {s.adverse_events}"
        )
    return ExitCode.OK


def run_show(args: argparse.Namespace) -> ExitCode:
    store, _ = _clinician(args)
    doc = store.detail(args.session_id)
    if args.json:
        emit_json(doc)
        return ExitCode.OK
    say(f"Session {doc['id']} of {doc['user']} on {doc['device_id']}, mode {doc['mode']}")
    say(
        f"  started {doc['started']}, {doc['status']}"
        + (f" ({doc['end_reason']})" if doc["end_reason"] else "")
    )
    say(f"  {_minutes(doc['duration_s'])}, paused {_minutes(doc['paused_s'])}")
    wpm = doc["reading_speed_wpm"]
    say(f"  {doc['words_presented']} words" + (f", {wpm:.0f} wpm" if wpm else ""))
    for e in doc["electrodes"]:
        say(
            f"  electrode {e['electrode']}: mean {e['mean_current_ma']} mA, peak "
            f"{e['max_current_ma']} mA, {e['mean_voltage_v']} V, {e['mean_impedance_kohm']} kΩ"
        )
    for c in doc["comfort_ratings"]:
        say(f"  comfort {c['rating']}/5 at {c['t']} ({c['via']})")
    for a in doc["adverse_reports"]:
        say(f"  ADVERSE {a['kind']} at {a['t']}: {a['note']}")
    for e in doc["events"]:
        if e["kind"] in ("fault", "emergency_stop", "limit_warning", "limit_reached"):
            say(f"  {e['kind']} {e['code']} at {e['t']} {e['detail']}".rstrip())
    return ExitCode.OK


def run_export(args: argparse.Namespace) -> ExitCode:
    from app.sessions.export import export_csv, export_json

    store, access = _clinician(args)
    out = writable_target(args.out)
    fn = export_csv if args.format == "csv" else export_json
    try:
        counts = fn(store, out, args.user, _since(args))
    except OSError as exc:
        raise BadInput(f"cannot write {out}: {exc.strerror or exc}") from exc
    access.audit(
        "clinician", "export", args.user, {"format": args.format, "out": str(out), **counts}
    )
    say(f"Exported {_count(counts['sessions'], 'session')} ({counts['rows']} records) to {out}")
    return ExitCode.OK


def run_report(args: argparse.Namespace) -> ExitCode:
    from app.sessions.report import write_report

    store, access = _clinician(args)
    out = writable_target(args.out)
    try:
        n = write_report(store, args.user, out)
    except OSError as exc:
        raise BadInput(f"cannot write {out}: {exc.strerror or exc}") from exc
    access.audit("clinician", "report", args.user, {"out": str(out), "sessions": n})
    if args.json:
        emit_json({"user": args.user, "out": str(out), "sessions": n})
    else:
        say(f"Report of {_count(n, 'session')} of {args.user} written to {out}")
    return ExitCode.OK


def run_pin(args: argparse.Namespace) -> ExitCode:
    conn = open_database(paths.database_path())
    access = ClinicianAccess(conn)
    current = _read_secret(args, "Current clinician PIN: ") if access.has_pin() else None
    new = _read_secret(args, "New clinician PIN: ")
    if not args.pin_stdin and _read_secret(args, "New PIN again: ") != new:
        raise BadInput("the two new PINs differ")
    access.set_pin(new, current)
    say("Clinician PIN set.")
    return ExitCode.OK


def run_limits(args: argparse.Namespace) -> ExitCode:
    store, access = _clinician(args)
    changing = any(v is not None for v in (args.max_session_min, args.daily_min, args.warn_min))
    limits = load_limits(store.conn, args.user)
    for flag, value in (
        ("--max-session-min", args.max_session_min),
        ("--daily-min", args.daily_min),
    ):
        if value is not None and not 0 < value <= MAX_LIMIT_MIN:  # False for NaN and 1e400 too
            raise BadInput(f"{flag} must be a number of minutes, more than 0, at most 1440 (a day)")
    if changing:
        old = limits or UsageLimits()
        try:
            warn = (
                warn_list(float(m) * 60 for m in args.warn_min.split(","))
                if args.warn_min
                else old.warn_before_s
            )
        except ValueError as exc:
            raise BadInput(
                f"--warn-min: {shorten(args.warn_min)!r} is not a list of minutes"
            ) from exc
        if not all(0 < w <= MAX_LIMIT_MIN * 60 for w in warn):
            raise BadInput("--warn-min: each warning is more than 0 and at most 1440 minutes ahead")
        limits = UsageLimits(
            args.max_session_min * 60 if args.max_session_min is not None else old.max_session_s,
            args.daily_min * 60 if args.daily_min is not None else old.daily_total_s,
            warn,
        )
        save_limits(store.conn, args.user, limits, access)
    doc = {"user": args.user, "limits": limits.as_json() if limits else None}
    if args.json:
        emit_json(doc)
    elif limits is None:
        say(f"No limits set for {args.user}.")
    else:
        say(
            f"{args.user}: session at most {_minutes(limits.max_session_s)}, "
            f"daily at most {_minutes(limits.daily_total_s)}, warnings "
            + ", ".join(_minutes(w) for w in limits.warn_before_s)
            + " ahead"
        )
    return ExitCode.OK


def run_adverse(args: argparse.Namespace) -> ExitCode:
    store, access = _clinician(args)
    store.summary(args.session_id)  # raises for a session that does not exist
    record = AdverseEvent(args.kind, args.note)
    with transaction(store.conn):
        add_adverse_event(store.conn, args.session_id, record.t_unix_s, record.kind, record.note)
        access._audit(
            "clinician",
            "adverse_event",
            store.summary(args.session_id).user,
            {"session_id": args.session_id, "kind": record.kind, "note": record.note},
        )
    doc = {"session_id": args.session_id, "kind": record.kind, "note": record.note,
           "t": iso(record.t_unix_s)}  # fmt: skip
    if args.json:
        emit_json(doc)
    else:
        say(f"Adverse event ({record.kind}) recorded for session {args.session_id}.")
    return ExitCode.OK


def run_sync(args: argparse.Namespace) -> ExitCode:
    from app.study.dsn import read_dsn
    from app.study.sync import sync

    if args.batch < 1:
        raise UsageError("--batch must be at least 1")
    dsn = read_dsn(args.to_file)  # before the PIN: a bad file costs no PIN attempt
    store, access = _clinician(args)
    result = sync(store.conn, dsn, batch_rows=args.batch)
    access.audit("clinician", "sync", None, result.as_json())
    if args.json:
        emit_json(result.as_json())
    elif result.rows_sent == 0:
        say("Study server up to date: nothing new to send.")
    else:
        say(
            f"Sent {result.rows_sent} records to the study server in {result.seconds:.1f} s"
            f" ({sum(result.new_on_server.values())} new there)."
        )
    return ExitCode.OK


def run_audit(args: argparse.Namespace) -> ExitCode:
    _, access = _clinician(args)
    trail = access.audit_trail(args.user)
    if args.json:
        emit_json({"audit": trail})
        return ExitCode.OK
    for a in trail:
        say(
            f"{iso(a['t_unix_s'])[:19]}  {a['actor']:<10} {a['action']:<14} "
            f"{a['user'] or '':<12} {a['detail']}"
        )
    return ExitCode.OK
