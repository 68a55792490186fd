"""One module per `fingereye` subcommand (or group); each defines ``register(subparsers)``.

Modules are discovered, so adding a command never touches the others. A command's handler takes
the parsed args and returns an :class:`app.errors.ExitCode` (or int).
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
from types import ModuleType


def register_modules_of(
    package: ModuleType, subparsers: argparse._SubParsersAction[argparse.ArgumentParser]
) -> None:
    """Call ``register(subparsers)`` of every module in a package, in name order."""
    for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{package.__name__}.{info.name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(subparsers)


def register_all(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    import sys

    register_modules_of(sys.modules[__name__], subparsers)
