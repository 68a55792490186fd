"""The `fingereye` command line: subcommands, exit codes, one-line errors."""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import sys
from collections.abc import Sequence

from app import __version__, logs, paths
from app.commands import register_all
from app.errors import ExitCode, exit_code_for

log = logging.getLogger(__name__)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        self.print_usage(sys.stderr)
        sys.stderr.write(f"fingereye: {message}\n")
        raise SystemExit(ExitCode.USAGE)


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The whole command line; with ``command``, only that subcommand (a faster start)."""
    parser = _Parser(
        prog="fingereye",
        description="Finger-Eye: printed words under your fingertip as braille and speech.",
    )
    parser.add_argument("--version", action="version", version=f"fingereye {__version__}")
    parser.add_argument("--home", metavar="DIR", help="keep profiles, sessions and logs in DIR")
    parser.add_argument("--verbose", action="store_true", help="more detail in the log file")
    sub: argparse._SubParsersAction[argparse.ArgumentParser] = parser.add_subparsers(
        dest="command", metavar="COMMAND", parser_class=_Parser
    )
    register_all(sub, command)
    return parser


def command_in(argv: Sequence[str]) -> str | None:
    """The subcommand named in ``argv`` (None for top-level help or version, or none)."""
    args = iter(argv)
    for arg in args:
        if arg in ("-h", "--help", "--version"):
            return None
        if arg == "--home":
            next(args, None)
        elif not arg.startswith("-"):
            return arg
    return None


MESSAGE_CHARS = 300


def one_line(message: str, limit: int = MESSAGE_CHARS) -> str:
    """An error message as one printable line of at most about ``limit`` characters."""
    text = " ".join(message.split())
    text = text.encode("utf-8", "backslashreplace").decode("utf-8")
    if len(text) > limit:
        text = f"{text[: limit - 30]}… ({len(text)} characters)"
    return text


def _error_text(exc: BaseException) -> str:
    text = one_line(str(exc))
    if text:
        return text
    if isinstance(exc, MemoryError):
        return "out of memory"
    return f"unexpected {type(exc).__name__}"


def _tolerant_streams() -> None:
    # A name that is not UTF-8 (kept by Python as surrogates) is printed as \xff, not a crash.
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is not None:
            with contextlib.suppress(ValueError, OSError):  # a replaced or closed stream
                reconfigure(errors="backslashreplace")


def main(argv: Sequence[str] | None = None) -> int:
    _tolerant_streams()
    # Tesseract spawns one thread per core by default, which is 3-4x slower on a 2-core board.
    os.environ.setdefault("OMP_THREAD_LIMIT", "1")
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(command_in(argv))
    args = parser.parse_args(argv)
    if args.home:
        paths.set_home(args.home)
    logs.configure(args.verbose)
    handler = getattr(args, "handler", None)
    if handler is None:
        parser.print_help(sys.stderr)
        return ExitCode.USAGE
    try:
        return int(handler(args) or ExitCode.OK)
    except KeyboardInterrupt:
        sys.stderr.write("fingereye: interrupted\n")
        return ExitCode.INTERRUPTED
    except BrokenPipeError:
        return ExitCode.OK
    except Exception as exc:  # every error ends as one line and an exit code, never a traceback
        code = exit_code_for(exc)
        log.exception("command %s failed", args.command)
        sys.stderr.write(f"fingereye: {_error_text(exc)}\n")
        return int(code)


if __name__ == "__main__":
    sys.exit(main())
