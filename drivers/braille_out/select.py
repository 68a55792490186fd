"""Choosing the braille output: a priority list and each output's side-effect-free ``check()``.

Order: the electrotactile glove, a BRLTTY display (BrlAPI), then none, so there is always an
output. The glove's output lives in ``drivers.braille_out.glove`` (the glove driver's module) and
is imported only when asked for, so this works before and without it.
"""

from __future__ import annotations

import importlib
import logging
from dataclasses import dataclass

from drivers.braille_out.base import BrailleOutput, NullBraille, RecordingBraille, TerminalBraille
from drivers.errors import DriverError

log = logging.getLogger(__name__)

PRIORITY: tuple[str, ...] = ("glove", "brlapi", "none")
NAMES: tuple[str, ...] = ("glove", "brlapi", "terminal", "recording", "none")


@dataclass(frozen=True)
class OutputStatus:
    name: str
    available: bool
    description: str


def output_class(name: str) -> type[BrailleOutput] | None:
    """The class of a named output, or None where its module is not there."""
    if name == "glove":
        try:
            module = importlib.import_module("drivers.braille_out.glove")
        except ModuleNotFoundError as exc:
            if exc.name != "drivers.braille_out.glove":
                raise  # the glove module exists but something it needs is missing
            return None
        cls = getattr(module, "GloveBraille", None)
        return cls if isinstance(cls, type) and issubclass(cls, BrailleOutput) else None
    if name == "brlapi":
        from drivers.braille_out.brlapi import BrlapiBraille

        return BrlapiBraille
    known: dict[str, type[BrailleOutput]] = {
        "terminal": TerminalBraille,
        "recording": RecordingBraille,
        "none": NullBraille,
    }
    return known.get(name)


def survey() -> list[OutputStatus]:
    """Every known output and whether it could run here (for `doctor` and the TUI)."""
    found = []
    for name in NAMES:
        cls = output_class(name)
        if cls is None:
            found.append(OutputStatus(name, False, "not installed"))
            continue
        found.append(OutputStatus(name, bool(cls.check()), cls.description))
    return found


def open_braille(name: str | None = None, **options: object) -> BrailleOutput:
    """The named output, or the first in :data:`PRIORITY` that checks and opens.

    Args:
        name: one of :data:`NAMES`; None picks by priority.
        options: passed to the chosen output's constructor (e.g. ``bus`` for the glove).

    Raises:
        DriverError: the named output is unknown, not here, or failed to open.
    """
    if name is not None:
        cls = output_class(name)
        if cls is None:
            raise DriverError(f"braille output {name!r} is not available here")
        if not cls.check():
            raise DriverError(f"braille output {name!r} is not connected")
        return cls(**options)
    for candidate in PRIORITY:
        cls = output_class(candidate)
        if cls is None or not cls.check():
            continue
        try:
            return cls(**options) if candidate != "none" else cls()
        except DriverError as exc:
            # A device that checked but then failed to open: say so, and try the next one.
            log.warning("braille output %s failed to open: %s", candidate, exc)
    return NullBraille()
