"""The one braille cell type used by every braille output.

A cell is an int 0-255 where bit n-1 raises dot n (ISO 11548-1, as BRLTTY and liblouis use);
its Unicode form is U+2800 + cell. Each device maps logical dots to its own electrodes or pins
with an explicit :class:`ElectrodeMap`.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

Cell = int
UNICODE_BRAILLE_BASE = 0x2800
BLANK: Cell = 0


def cell_from_dots(dots: Iterable[int]) -> Cell:
    """Build a cell from dot numbers 1-8."""
    cell = 0
    for dot in dots:
        if not 1 <= dot <= 8:
            raise ValueError(f"braille dot {dot} is not between 1 and 8")
        cell |= 1 << (dot - 1)
    return cell


def dots_of(cell: Cell) -> tuple[int, ...]:
    """The raised dot numbers of a cell, ascending."""
    check_cell(cell)
    return tuple(n + 1 for n in range(8) if cell & (1 << n))


def check_cell(cell: Cell) -> Cell:
    if not isinstance(cell, int) or not 0 <= cell <= 0xFF:
        raise ValueError(f"braille cell {cell!r} is not an int 0-255")
    return cell


def to_unicode(cells: Iterable[Cell]) -> str:
    """Unicode braille (U+2800 block) of a sequence of cells."""
    return "".join(chr(UNICODE_BRAILLE_BASE + check_cell(c)) for c in cells)


def from_unicode(text: str) -> list[Cell]:
    """Cells of a Unicode braille string; spaces become blank cells."""
    cells = []
    for ch in text:
        code = ord(ch)
        if UNICODE_BRAILLE_BASE <= code <= UNICODE_BRAILLE_BASE + 0xFF:
            cells.append(code - UNICODE_BRAILLE_BASE)
        elif ch == " ":
            cells.append(BLANK)
        else:
            raise ValueError(f"{ch!r} is not a Unicode braille character")
    return cells


def dots_label(cell: Cell) -> str:
    """Dot numbers as a user would say them, e.g. 'dots 1 2 5', or 'blank'."""
    dots = dots_of(cell)
    return "dots " + " ".join(str(d) for d in dots) if dots else "blank"


@dataclass(frozen=True)
class ElectrodeMap:
    """Which electrode carries each logical braille dot on one glove.

    ``electrode_for_dot[i]`` is the electrode index (0-based) driven for dot i+1.
    """

    electrode_for_dot: tuple[int, ...]

    def __post_init__(self) -> None:
        n = len(self.electrode_for_dot)
        if n not in (6, 8):
            raise ValueError("a glove has 6 or 8 electrodes")
        if sorted(self.electrode_for_dot) != list(range(n)):
            raise ValueError("electrode map must use each electrode exactly once")

    @property
    def electrode_count(self) -> int:
        return len(self.electrode_for_dot)

    def electrode_mask(self, cell: Cell) -> int:
        """Bit mask of electrodes to drive for a cell (bit e = electrode e)."""
        mask = 0
        for dot in dots_of(cell):
            if dot > self.electrode_count:
                continue  # dots 7 and 8 have no electrode on a six-electrode glove
            mask |= 1 << self.electrode_for_dot[dot - 1]
        return mask

    def cell_for_mask(self, mask: int) -> Cell:
        """Inverse of :meth:`electrode_mask`."""
        dots = [d + 1 for d, e in enumerate(self.electrode_for_dot) if mask & (1 << e)]
        return cell_from_dots(dots)


# Electrodes numbered down the left column then down the right, as the dots are.
SIX_ELECTRODES = ElectrodeMap((0, 1, 2, 3, 4, 5))
EIGHT_ELECTRODES = ElectrodeMap((0, 1, 2, 4, 5, 6, 3, 7))


def electrode_map_for(count: int, order: Sequence[int] | None = None) -> ElectrodeMap:
    if order is not None:
        return ElectrodeMap(tuple(order))
    if count == 6:
        return SIX_ELECTRODES
    if count == 8:
        return EIGHT_ELECTRODES
    raise ValueError("a glove has 6 or 8 electrodes")
