"""`fingereye study`: a study across many gloves on one PostgreSQL server.

init (the study's owner makes or migrates the schema), enrol (on a device, behind the clinician
PIN: this user is that study participant), report (the clinician's report across devices, per
participant and week). Devices push with `fingereye sessions sync`. See docs/study.md.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from app.errors import BadInput, ExitCode
from app.output import emit_json, say

if TYPE_CHECKING:
    _SubParsers = argparse._SubParsersAction[argparse.ArgumentParser]

_CODE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,39}$")


def register(sub: _SubParsers) -> None:
    p = sub.add_parser("study", help="a study across many gloves: schema, enrolment, report")
    inner: _SubParsers = p.add_subparsers(dest="study_cmd", metavar="ACTION", parser_class=type(p))

    def dsn_arg(q: argparse.ArgumentParser, flag: str) -> None:
        q.add_argument(
            flag,
            dest="dsn_file",
            metavar="PATH",
            help="file (mode 0600) holding the server's connection string;"
            " else $FINGEREYE_STUDY_DSN",
        )

    q = inner.add_parser("init", help="create or migrate the study schema (the study's owner)")
    dsn_arg(q, "--to-file")
    q.add_argument("--json", action="store_true", help="print one JSON document")
    q.set_defaults(handler=run_init)

    q = inner.add_parser("enrol", help="on a device: this user is that study participant (PIN)")
    q.add_argument("--user", required=True, help="the user's name on this device")
    q.add_argument("--participant", required=True, metavar="CODE", help="e.g. P007")
    q.add_argument("--json", action="store_true", help="print one JSON document")
    q.add_argument("--pin-stdin", action="store_true", help="read the clinician PIN from stdin")
    q.set_defaults(handler=run_enrol)

    q = inner.add_parser("report", help="per participant and week, across every device")
    dsn_arg(q, "--from-file")
    q.add_argument("--out", metavar="FILE", help="report.html to write (mode 0600)")
    q.add_argument("--csv", metavar="FILE", help="also write the weekly table as CSV (0600)")
    q.add_argument("--json", action="store_true", help="print the weekly table as JSON")
    q.set_defaults(handler=run_report)

    def no_action(_args: argparse.Namespace) -> int:
        p.print_help(sys.stderr)
        return ExitCode.USAGE

    p.set_defaults(handler=no_action)


def _writable(path: str | None, flag: str) -> Path | None:
    if path is None:
        return None
    out = Path(path)
    if not out.parent.is_dir():
        raise BadInput(f"{flag}: cannot write {out}: no folder {out.parent}")
    return out


def run_init(args: argparse.Namespace) -> ExitCode:
    from app.study.dsn import describe, read_dsn
    from app.study.server import connect, migrate

    dsn = read_dsn(args.dsn_file)
    with connect(dsn) as pg:
        before, after = migrate(pg)
    doc = {"server": describe(dsn), "schema_version_before": before, "schema_version": after}
    if args.json:
        emit_json(doc)
    elif before == after:
        say(f"Study schema already at version {after} on {doc['server']}.")
    else:
        say(f"Study schema migrated from version {before} to {after} on {doc['server']}.")
    return ExitCode.OK


def run_enrol(args: argparse.Namespace) -> ExitCode:
    from app.commands.sessions import _clinician
    from app.sessions.repository.sync import SyncSource

    code = args.participant.strip()
    if not _CODE.match(code):
        raise BadInput(
            "a participant code is letters, digits, '.', '_' or '-' (at most 40), e.g. P007"
        )
    store, access = _clinician(args)
    source = SyncSource(store.conn)
    before = source.enrolments().get(args.user)
    source.enrol(args.user, code)
    access.audit("clinician", "study_enrol", args.user, {"participant": code, "was": before})
    doc = {"user": args.user, "participant": code, "device_uid": source.device_uid()}
    if args.json:
        emit_json(doc)
    else:
        say(f"{args.user} on this device is study participant {code}.")
    return ExitCode.OK


def run_report(args: argparse.Namespace) -> ExitCode:
    from app.study.dsn import read_dsn
    from app.study.report import weekly_rows, write_csv, write_html
    from app.study.server import check_schema, connect

    out = _writable(args.out, "--out")
    csv_out = _writable(args.csv, "--csv")
    if out is None and csv_out is None and not args.json:
        raise BadInput("say what to make: --out report.html, --csv FILE and/or --json")
    dsn = read_dsn(args.dsn_file)
    with connect(dsn) as pg:
        check_schema(pg)
        rows = weekly_rows(pg)
    try:
        if out is not None:
            write_html(rows, out)
        if csv_out is not None:
            write_csv(rows, csv_out)
    except OSError as exc:
        raise BadInput(f"cannot write the report: {exc.strerror or exc}") from exc
    participants = len({r.participant for r in rows})
    if args.json:
        emit_json({"participants": participants, "weeks": [r.as_json() for r in rows]})
    else:
        made = " and ".join(str(p) for p in (out, csv_out) if p is not None)
        say(f"Study report of {participants} participants ({len(rows)} weeks) written to {made}")
    return ExitCode.OK
