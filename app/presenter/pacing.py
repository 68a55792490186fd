"""Reading speed (words per minute) to cell, word and line durations."""

from __future__ import annotations

from dataclasses import dataclass

MIN_WPM = 10
MAX_WPM = 400
# An average English word is about five cells in grade 2 braille; with the longer pause at a
# word end (two cell times) a word takes seven cell times, so at N wpm a cell lasts 60/(7N) s.
AVERAGE_CELLS_PER_WORD = 5
WORD_GAP_CELLS = 2.0
LINE_GAP_CELLS = 5.0
# Part of each cell time the cell is on; the rest is blank, so two equal cells in a row
# ("ll", "ee") are felt as two.
CELL_ON_FRACTION = 0.8


class BadSpeed(ValueError):
    """A reading speed outside what a reader can use."""


@dataclass(frozen=True)
class Pacing:
    """Durations for one reading speed; every duration in seconds."""

    reading_speed_wpm: int
    cell_s: float  # one cell: on, then a short blank
    cell_on_s: float
    cell_gap_s: float
    word_gap_s: float  # blank after a word's last cell (instead of the short cell gap)
    line_gap_s: float  # blank after a line's last word (instead of the word gap)

    @property
    def word_s(self) -> float:
        """Time an average word takes, gap included: 60 / wpm."""
        return 60.0 / self.reading_speed_wpm

    @classmethod
    def for_wpm(cls, reading_speed_wpm: int) -> Pacing:
        wpm = int(reading_speed_wpm)
        if not MIN_WPM <= wpm <= MAX_WPM:
            raise BadSpeed(f"reading speed {wpm} wpm is outside {MIN_WPM}-{MAX_WPM}")
        cell_s = 60.0 / wpm / (AVERAGE_CELLS_PER_WORD + WORD_GAP_CELLS)
        return cls(
            reading_speed_wpm=wpm,
            cell_s=cell_s,
            cell_on_s=cell_s * CELL_ON_FRACTION,
            cell_gap_s=cell_s * (1.0 - CELL_ON_FRACTION),
            word_gap_s=cell_s * WORD_GAP_CELLS,
            line_gap_s=cell_s * LINE_GAP_CELLS,
        )

    def word_cells_s(self, cell_count: int) -> float:
        """How long a word's cells take, without the gap after its last cell."""
        if cell_count <= 0:
            return 0.0
        return cell_count * self.cell_s - self.cell_gap_s
