"""`fingereye bench NAME`: the benchmarks that reproduce the research's figures.

Each benchmark is a module in :mod:`app.bench` with ``register(subparsers)``, discovered like the
top-level commands, so benchmarks are added without touching each other.
"""

from __future__ import annotations

import argparse
import sys

from app import bench
from app.commands import register_modules_of


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("bench", help="run a benchmark and print its figures")
    inner: argparse._SubParsersAction[argparse.ArgumentParser] = p.add_subparsers(
        dest="bench", metavar="BENCHMARK", parser_class=type(p)
    )
    register_modules_of(bench, inner)

    def no_benchmark(_args: argparse.Namespace) -> int:
        p.print_help(sys.stderr)
        return 2

    p.set_defaults(handler=no_benchmark)
