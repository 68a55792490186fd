"""One module per `fingereye` subcommand (or group); each defines ``register(subparsers)``.

Modules are discovered, so adding a command never touches the others. A command's handler takes
the parsed args and returns an :class:`app.errors.ExitCode` (or int).
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil


def register_all(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{__name__}.{info.name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(subparsers)
