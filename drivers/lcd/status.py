"""What the helper's LCD shows: the current word, the mode, the stimulation intensity, faults."""

from __future__ import annotations

from collections.abc import Sequence

from drivers.cells import Cell
from drivers.lcd.hd44780 import Hd44780

MODE_LABELS = {"braille": "BRL", "audio": "AUD", "both": "B+A"}


class StatusLcd:
    """Lays the reading status out on a 16x2 or 20x4 LCD.

    16x2: the word; then mode, speed and intensity, or the first fault.
    20x4: the word; its braille cells drawn as dots (or the mode and speed when no cells are
    given); intensity with the mode; faults (or "OK").
    """

    def __init__(self, lcd: Hd44780) -> None:
        self.lcd = lcd

    def layout(
        self,
        word: str,
        mode: str,
        intensity_ma: float | None = None,
        faults: Sequence[str] = (),
        reading_speed_wpm: int | None = None,
        paused: bool = False,
        with_cells: bool = False,
    ) -> list[str]:
        """The text rows; with ``with_cells`` row 2 is left for the braille dots (20x4)."""
        cols = self.lcd.geometry.columns
        label = MODE_LABELS.get(mode, mode[:3].upper())
        speed = f" {reading_speed_wpm}wpm" if reading_speed_wpm else ""
        intensity = f"{intensity_ma:.2f}mA" if intensity_ma is not None else "--mA"
        state = " PAUSE" if paused else ""
        if self.lcd.geometry.rows == 2:
            second = f"{label}{speed} {intensity}{state}"
            if faults:
                second = f"FAULT {faults[0]}"
            return [word[:cols], second[:cols]]
        fault_line = ("FAULT " + ", ".join(faults)) if faults else "OK"
        if with_cells:
            return [
                word[:cols],
                "",
                f"{label} {intensity}{speed}{state}"[:cols],
                fault_line[:cols],
            ]
        return [
            word[:cols],
            f"Mode {label}{speed}{state}"[:cols],
            f"Intensity {intensity}"[:cols],
            fault_line[:cols],
        ]

    def update(
        self,
        word: str,
        mode: str,
        intensity_ma: float | None = None,
        faults: Sequence[str] = (),
        reading_speed_wpm: int | None = None,
        paused: bool = False,
        cells: Sequence[Cell] = (),
    ) -> list[str]:
        """Show the status; returns the text lines as laid out (before LCD character mapping).

        On a 20x4 LCD, ``cells`` (the word's braille) replace the second row with dots.
        """
        with_cells = bool(cells) and self.lcd.geometry.rows == 4
        lines = self.layout(word, mode, intensity_ma, faults, reading_speed_wpm, paused, with_cells)
        if with_cells:
            self.lcd.write_line(0, lines[0])
            self.lcd.write_cells(1, cells)
            for row in (2, 3):
                self.lcd.write_line(row, lines[row])
        else:
            self.lcd.show(lines)
        return lines
