"""`fingereye bench NAME`: the benchmarks that reproduce the research's figures.

The benchmarks live in the source checkout's ``benchmarks/`` (beside the real test data they
read); those with ``register(subparsers)`` are offered here. An installed copy without the
checkout says so in one line.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

from app.errors import ExitCode, MissingDependency

ROOT = Path(__file__).resolve().parents[2]
MODULES = ("benchmarks._follow_page", "benchmarks.ptz")


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("bench", help="run a benchmark and print its figures")
    inner: argparse._SubParsersAction[argparse.ArgumentParser] = p.add_subparsers(
        dest="bench", metavar="BENCHMARK", parser_class=type(p)
    )
    if (ROOT / "benchmarks" / "__init__.py").is_file():
        if str(ROOT) not in sys.path:
            sys.path.append(str(ROOT))
        for name in MODULES:
            importlib.import_module(name).register(inner)

    def no_benchmark(_args: argparse.Namespace) -> int:
        if not (ROOT / "benchmarks" / "__init__.py").is_file():
            raise MissingDependency(
                "the benchmarks run from a source checkout of Finger-Eye (make bench there)"
            )
        p.print_help(sys.stderr)
        return ExitCode.USAGE

    p.set_defaults(handler=no_benchmark)
