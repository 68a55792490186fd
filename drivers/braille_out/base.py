"""The braille output interface and the outputs that need no hardware."""

from __future__ import annotations

import json
import sys
import time
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from drivers.cells import Cell, check_cell, to_unicode


@dataclass(frozen=True)
class ShownCells:
    t_s: float  # monotonic time the cells reached the output
    cells: tuple[Cell, ...]
    text: str | None


class BrailleOutput(ABC):
    name = "braille"
    description = ""
    # How many cells the reader feels at once: 1 for an output that presents one cell at a time
    # (the electrotactile glove), None for a display that shows a whole word or line.
    cells_at_once: int | None = None
    # Cells on a display's line (None: no limit, e.g. a recording or the terminal).
    cell_count: int | None = None

    @classmethod
    @abstractmethod
    def check(cls) -> bool:
        """Whether this output can run here; no side effects."""

    @abstractmethod
    def show(self, cells: Sequence[Cell], text: str | None = None) -> None:
        """Present cells (a single cell for the glove, a line for a display)."""

    def clear(self) -> None:
        self.show(())

    def read_command(self, timeout_s: float = 0.0) -> str | None:
        """A reading command from the output's own keys (a display's panning keys), if any.

        Returns one of the presenter's command names ("previous_word", "next_word",
        "next_line", "previous_line", "repeat_word") or None when no key was pressed in time.
        """
        return None

    def close(self) -> None:  # noqa: B027 - outputs without resources need nothing
        """Leave the output blank and release it."""


class NullBraille(BrailleOutput):
    name = "none"
    description = "no braille output"

    @classmethod
    def check(cls) -> bool:
        return True

    def show(self, cells: Sequence[Cell], text: str | None = None) -> None:
        for c in cells:
            check_cell(c)


class RecordingBraille(BrailleOutput):
    """Records every presentation with its time; optionally as JSON lines to a file or stream."""

    name = "recording"
    description = "records cells with timestamps (tests)"

    def __init__(
        self,
        stream: TextIO | Path | None = None,
        cells_at_once: int | None = None,
        cell_count: int | None = None,
    ) -> None:
        self.shown: list[ShownCells] = []
        self._stream = stream
        self.cells_at_once = cells_at_once
        self.cell_count = cell_count
        self.closed = False

    @classmethod
    def check(cls) -> bool:
        return True

    def show(self, cells: Sequence[Cell], text: str | None = None) -> None:
        item = ShownCells(time.monotonic(), tuple(check_cell(c) for c in cells), text)
        self.shown.append(item)
        if self._stream is not None:
            line = json.dumps({"t_s": round(item.t_s, 6), "cells": list(item.cells), "text": text})
            if isinstance(self._stream, Path):
                with self._stream.open("a", encoding="utf-8") as f:
                    f.write(line + "\n")
            else:
                self._stream.write(line + "\n")

    def close(self) -> None:
        self.closed = True


class TerminalBraille(BrailleOutput):
    """Unicode braille on the terminal, one line per word: what a sighted helper sees."""

    name = "terminal"
    description = "Unicode braille on the terminal"

    def __init__(self, stream: TextIO | None = None) -> None:
        self._stream = stream or sys.stdout

    @classmethod
    def check(cls) -> bool:
        return True

    def show(self, cells: Sequence[Cell], text: str | None = None) -> None:
        braille = to_unicode(cells)
        self._stream.write(f"{braille}  {text}\n" if text else f"{braille}\n")
        self._stream.flush()
