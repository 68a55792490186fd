"""`fingereye doctor [--json]`."""

from __future__ import annotations

import argparse

from app import i18n
from app.doctor import demo_ready, language_status, run_checks
from app.errors import ExitCode
from app.i18n import N_, _
from app.languages import checked
from app.output import emit_json, say
from profiles import languages

#: What doctor's lines are called, in the reader's language (the JSON keeps these names).
SAID_NAMES = {
    "ok": N_("ok"),
    "missing": N_("missing"),
    "optional": N_("optional"),
    "BRLTTY": N_("BRLTTY"),
    "I2C buses": N_("I2C buses"),
    "audio input": N_("audio input"),
    "audio output": N_("audio output"),
    "braille tables": N_("braille tables"),
    "cameras": N_("cameras"),
    "ocr engines": N_("ocr engines"),
    "pyttsx3 voices": N_("pyttsx3 voices"),
    "reading languages": N_("reading languages"),
    "tesseract eng data": N_("tesseract eng data"),
}


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("doctor", help="check that everything Finger-Eye needs is installed")
    p.add_argument(
        "--lang", metavar="CODE", help="say the lines in this language (en, fr); JSON stays English"
    )
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> ExitCode:
    if args.lang and not args.json:
        i18n.use(languages.primary(checked(args.lang)).code)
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
            line = f"{_said(c.status):8} {_said(c.name)}: {c.detail}"
            if c.status != "ok" and c.fix:
                line += _(" (fix: {fix})").format(fix=c.fix)
            say(line)
        say(_("Ready for the demo.") if ready else _("Not ready: install what is missing above."))
    return ExitCode.OK if ready else ExitCode.MISSING_DEPENDENCY


def _said(name: str) -> str:
    return _(SAID_NAMES[name]) if name in SAID_NAMES else name
