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


def register_all(
    subparsers: argparse._SubParsersAction[argparse.ArgumentParser], only: str | None = None
) -> None:
    """Register every command; with ``only`` (the command a user typed), just its module.

    Importing every command's module costs about 0.5 s of CPU at start (OCR, the follower,
    the PTZ pipeline, the trials); ``fingereye demo`` needs none of them before its first
    prompt. A command whose module has another name falls back to all of them.
    """
    import sys

    package = sys.modules[__name__]
    names = {info.name for info in pkgutil.iter_modules(package.__path__)}
    if only is not None and only.isidentifier() and only in names:
        module = importlib.import_module(f"{__name__}.{only}")
        register = getattr(module, "register", None)
        if register is not None:
            register(subparsers)
            if only in subparsers.choices:
                return
    register_modules_of(package, subparsers)
