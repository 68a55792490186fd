"""A large diagram of braille cells: raised dots ●, flat dots ○, and the dot numbers in words."""

from __future__ import annotations

from collections.abc import Sequence

from textual.widgets import Static

from drivers.cells import Cell, dots_label

# Dot n sits at (row, column) in the 4x2 grid of an eight-dot cell (ISO 11548-1 numbering).
_POSITION = {1: (0, 0), 2: (1, 0), 3: (2, 0), 7: (3, 0), 4: (0, 1), 5: (1, 1), 6: (2, 1), 8: (3, 1)}
RAISED = "●"
FLAT = "○"
MAX_CELLS = 8  # wider words wrap onto a second row of cells


def diagram_lines(cells: Sequence[Cell], six_dot: bool = True) -> list[str]:
    """The text of the diagram: one block of rows per group of up to MAX_CELLS cells."""
    if not cells:
        return ["(no cell)"]
    rows = 3 if six_dot and all(c < 0x40 for c in cells) else 4
    lines: list[str] = []
    for start in range(0, len(cells), MAX_CELLS):
        group = cells[start : start + MAX_CELLS]
        for r in range(rows):
            parts = []
            for cell in group:
                left = RAISED if cell & (1 << (_dot_at(r, 0) - 1)) else FLAT
                right = RAISED if cell & (1 << (_dot_at(r, 1) - 1)) else FLAT
                parts.append(f"{left} {right}")
            lines.append("   ".join(parts))
        lines.append("")
    return lines[:-1]


def _dot_at(row: int, column: int) -> int:
    return next(d for d, pos in _POSITION.items() if pos == (row, column))


def dots_sentence(cells: Sequence[Cell]) -> str:
    """The cells as a reader would say them: 'dots 6; dots 1 4 5 6'."""
    return "; ".join(dots_label(c) for c in cells) if cells else "no cell"


class DotDiagram(Static):
    """The current word's cells drawn large, with the dot numbers written out underneath."""

    def show_cells(self, cells: Sequence[Cell]) -> None:
        self.update("\n".join([*diagram_lines(cells), "", dots_sentence(cells)]))
