"""`fingereye doctor [--json]`."""

from __future__ import annotations

import argparse

from app.doctor import demo_ready, language_status, run_checks
from app.errors import ExitCode
from app.output import emit_json, say


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("doctor", help="check that everything Finger-Eye needs is installed")
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> ExitCode:
    results = run_checks()
    ready = demo_ready(results)
    if args.json:
        emit_json(
            {
                "ready": ready,
                "checks": [c.as_json() for c in results],
                "languages": language_status(),
            }
        )
    else:
        for c in results:
            line = f"{c.status:8} {c.name}: {c.detail}"
            if c.status != "ok" and c.fix:
                line += f" (fix: {c.fix})"
            say(line)
        say("Ready for the demo." if ready else "Not ready: install what is missing above.")
    return ExitCode.OK if ready else ExitCode.MISSING_DEPENDENCY
