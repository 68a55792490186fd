"""HD44780 character LCD driven through a PCF8574 I2C backpack, 4-bit mode.

The backpack's eight outputs drive the LCD: P0 RS, P1 RW, P2 E, P3 backlight, P4-P7 D4-D7 (the
common wiring; another one is given as a :class:`BackpackPins`). Each byte to the LCD goes as
two nibbles, each latched by a pulse on E. Registers and timings are HD44780 datasheet values.
"""

from __future__ import annotations

import logging
import time
import unicodedata
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from drivers.bus import I2CBus
from drivers.cells import Cell, dots_of
from drivers.errors import DeviceNotFound, HardwareFault

log = logging.getLogger(__name__)

DEFAULT_ADDRESS = 0x27  # PCF8574; the PCF8574A answers at 0x3F

# HD44780 instructions
CLEAR = 0x01
HOME = 0x02
ENTRY_MODE = 0x04
ENTRY_INCREMENT = 0x02
DISPLAY_CONTROL = 0x08
DISPLAY_ON = 0x04
FUNCTION_SET = 0x20
FUNCTION_2_LINES = 0x08
SET_CGRAM = 0x40
SET_DDRAM = 0x80

CLEAR_S = 0.002  # clear and home take 1.52 ms
COMMAND_S = 0.00005  # other instructions 37 µs
POWER_UP_S = 0.05


@dataclass(frozen=True)
class BackpackPins:
    """Which PCF8574 output bit drives each LCD pin."""

    rs: int = 0x01
    rw: int = 0x02
    enable: int = 0x04
    backlight: int = 0x08
    data_shift: int = 4  # D4-D7 on P4-P7


@dataclass(frozen=True)
class LcdGeometry:
    columns: int
    rows: int

    def __post_init__(self) -> None:
        if (self.columns, self.rows) not in ((16, 2), (20, 4), (16, 4), (20, 2)):
            raise ValueError(f"no HD44780 layout {self.columns}x{self.rows}")

    def row_address(self, row: int) -> int:
        """DDRAM address of a row's first character (rows 3 and 4 continue rows 1 and 2)."""
        return (0x00, 0x40, self.columns, 0x40 + self.columns)[row]


LCD_16X2 = LcdGeometry(16, 2)
LCD_20X4 = LcdGeometry(20, 4)

CUSTOM_CHARS = 8  # CGRAM holds eight 5x8 characters
# Where each braille dot sits in a 5x8 character: (pixel row, bit; bit 4 is the left column).
DOT_PIXELS = {
    1: (0, 3),
    2: (2, 3),
    3: (4, 3),
    4: (0, 1),
    5: (2, 1),
    6: (4, 1),
    7: (6, 3),
    8: (6, 1),
}


def braille_glyph(cell: Cell) -> tuple[int, ...]:
    """The 5x8 pixel rows that draw a braille cell's raised dots."""
    rows = [0] * 8
    for dot in dots_of(cell):
        row, bit = DOT_PIXELS[dot]
        rows[row] |= 1 << bit
    return tuple(rows)


def lcd_text(text: str) -> str:
    """Text in the characters an HD44780 (ROM A00) shows: accents dropped, the rest '?'."""
    out = []
    for ch in unicodedata.normalize("NFKD", text):
        if unicodedata.combining(ch):
            continue
        out.append(ch if 0x20 <= ord(ch) <= 0x7D and ch != "\\" else "?")
    return "".join(out)


class Hd44780:
    """An HD44780 LCD on an I2C bus behind a PCF8574 backpack.

    Args:
        bus: the I2C bus (``smbus2.SMBus`` or a simulator).
        address: the backpack's 7-bit address.
        geometry: 16x2 or 20x4.
        sleep: the delay function (a simulator passes one that does not wait).
    """

    def __init__(
        self,
        bus: I2CBus,
        address: int = DEFAULT_ADDRESS,
        geometry: LcdGeometry = LCD_16X2,
        pins: BackpackPins | None = None,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.bus = bus
        self.address = address
        self.geometry = geometry
        self.pins = pins or BackpackPins()
        self._sleep = sleep
        self._backlight = self.pins.backlight
        self._shown: list[str] = [""] * geometry.rows
        self._glyphs: list[tuple[int, ...] | None] = [None] * CUSTOM_CHARS
        self._open()

    def _write(self, value: int) -> None:
        try:
            self.bus.write_byte(self.address, value & 0xFF)
        except OSError as exc:  # no acknowledge: nothing at that address
            raise HardwareFault(f"LCD backpack at 0x{self.address:02x} stopped answering") from exc

    def _nibble(self, nibble: int, rs: bool) -> None:
        byte = ((nibble & 0x0F) << self.pins.data_shift) | self._backlight
        if rs:
            byte |= self.pins.rs
        self._write(byte | self.pins.enable)  # E high ...
        self._write(byte)  # ... and its falling edge latches the nibble

    def _send(self, value: int, rs: bool = False) -> None:
        self._nibble(value >> 4, rs)
        self._nibble(value, rs)
        self._sleep(CLEAR_S if not rs and value in (CLEAR, HOME) else COMMAND_S)

    def _open(self) -> None:
        try:
            self.bus.write_byte(self.address, self._backlight)
        except OSError as exc:
            raise DeviceNotFound(
                f"no LCD backpack answers at I2C address 0x{self.address:02x}"
            ) from exc
        self._sleep(POWER_UP_S)
        # The datasheet's reset by instruction: 8-bit mode three times, then 4-bit mode.
        for delay_s in (0.0045, 0.0045, 0.00015):
            self._nibble(0x03, rs=False)
            self._sleep(delay_s)
        self._nibble(0x02, rs=False)
        self._sleep(COMMAND_S)
        self._send(FUNCTION_SET | (FUNCTION_2_LINES if self.geometry.rows > 1 else 0))
        self._send(DISPLAY_CONTROL | DISPLAY_ON)
        self._send(CLEAR)
        self._send(ENTRY_MODE | ENTRY_INCREMENT)

    def set_backlight(self, on: bool) -> None:
        self._backlight = self.pins.backlight if on else 0
        self._write(self._backlight)

    def clear(self) -> None:
        self._send(CLEAR)
        self._shown = [""] * self.geometry.rows

    def write_line(self, row: int, text: str) -> None:
        """Show text on a row, padded or cut to the width; unchanged rows are not resent."""
        if not 0 <= row < self.geometry.rows:
            raise ValueError(f"the LCD has no row {row + 1}")
        line = lcd_text(text)[: self.geometry.columns].ljust(self.geometry.columns)
        if self._shown[row] == line:
            return
        self._send(SET_DDRAM | self.geometry.row_address(row))
        for ch in line:
            self._send(ord(ch), rs=True)
        self._shown[row] = line

    def define_char(self, slot: int, rows: Sequence[int]) -> None:
        """Load a 5x8 custom character into CGRAM slot 0-7 (unchanged ones are not resent)."""
        if not 0 <= slot < CUSTOM_CHARS or len(rows) != 8:
            raise ValueError("a custom character is slot 0-7 with 8 pixel rows")
        glyph = tuple(r & 0x1F for r in rows)
        if self._glyphs[slot] == glyph:
            return
        self._send(SET_CGRAM | (slot << 3))
        for r in glyph:
            self._send(r, rs=True)
        # Every row write starts with a DDRAM address, so leaving the counter in CGRAM is fine;
        # rows already showing this slot change on the glass at once.
        self._glyphs[slot] = glyph

    def write_cells(self, row: int, cells: Sequence[Cell]) -> int:
        """Draw braille cells on a row as custom characters; returns how many fit.

        Only eight different cells fit in CGRAM, and only a row's width: cells past either
        limit are not drawn (the caller shows the word's text too).
        """
        slots: dict[Cell, int] = {}
        codes: list[int] = []
        for cell in cells[: self.geometry.columns]:
            if cell not in slots:
                if len(slots) == CUSTOM_CHARS:
                    break
                slots[cell] = len(slots)
            codes.append(slots[cell])
        for cell, slot in slots.items():
            self.define_char(slot, braille_glyph(cell))
        line = "".join(chr(c) for c in codes).ljust(self.geometry.columns)
        if self._shown[row] != line:
            self._send(SET_DDRAM | self.geometry.row_address(row))
            for ch in line:
                self._send(ord(ch), rs=True)
            self._shown[row] = line
        return len(codes)

    def show(self, lines: list[str]) -> None:
        for row in range(self.geometry.rows):
            self.write_line(row, lines[row] if row < len(lines) else "")

    @property
    def lines(self) -> list[str]:
        """What the driver last put on each row."""
        return list(self._shown)

    def close(self) -> None:
        """Blank the display and switch the backlight off."""
        try:
            self.clear()
            self._send(DISPLAY_CONTROL)  # display off
            self.set_backlight(False)
        except HardwareFault:
            # A backpack that vanished is off already; say so in the log, nothing else to do.
            log.warning("LCD at 0x%02x did not answer while closing", self.address)
