"""What the helper's LCD shows: the current word, the mode, the stimulation intensity, faults."""

from __future__ import annotations

from collections.abc import Sequence

from drivers.lcd.hd44780 import Hd44780

MODE_LABELS = {"braille": "BRL", "audio": "AUD", "both": "B+A"}


class StatusLcd:
    """Lays the reading status out on a 16x2 or 20x4 LCD.

    16x2: the word; then mode, speed and intensity, or the first fault.
    20x4: the word; mode and speed; intensity; faults (or "OK").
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
    ) -> list[str]:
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
    ) -> list[str]:
        """Show the status; returns the lines as laid out (before LCD character mapping)."""
        lines = self.layout(word, mode, intensity_ma, faults, reading_speed_wpm, paused)
        self.lcd.show(lines)
        return lines
