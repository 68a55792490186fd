"""A PCF8574 backpack with an HD44780 behind it, simulated from the I2C bytes it receives.

It decodes what a real LCD would: the E falling edges latch nibbles, the reset-by-instruction
sequence and the switch to 4-bit mode, instructions (clear, home, entry mode, display control,
DDRAM/CGRAM address) and data into DDRAM; :meth:`lines` is the text a person would read.
"""

from __future__ import annotations

from collections.abc import Sequence

from drivers.lcd.hd44780 import DEFAULT_ADDRESS, LCD_16X2, BackpackPins, LcdGeometry


class LcdBackpackSimulator:
    """An I2C bus holding one PCF8574+HD44780 at ``address`` (satisfies drivers.bus.I2CBus)."""

    def __init__(
        self,
        geometry: LcdGeometry = LCD_16X2,
        address: int = DEFAULT_ADDRESS,
        pins: BackpackPins | None = None,
    ) -> None:
        self.geometry = geometry
        self.address = address
        self.pins = pins or BackpackPins()
        self.port = 0xFF  # PCF8574 outputs are high after power-up
        self.ddram = [0x20] * 0x80
        self.cgram = [0] * 64
        self.address_counter = 0
        self.in_cgram = False
        self.four_bit = False
        self.display_on = False
        self.two_lines = False
        self.increment = True
        self._high_nibble: int | None = None
        self.writes = 0
        self.instructions: list[int] = []

    # -- the I2C side -----------------------------------------------------------------------

    def _check(self, i2c_addr: int) -> None:
        if i2c_addr != self.address:
            raise OSError(121, "Remote I/O error")  # no acknowledge, as smbus2 reports it

    def write_byte(self, i2c_addr: int, value: int, force: bool | None = None) -> None:
        self._check(i2c_addr)
        value &= 0xFF
        self.writes += 1
        enable = self.pins.enable
        if self.port & enable and not value & enable:
            self._latch(self.port)  # the HD44780 reads D4-D7 and RS on E's falling edge
        self.port = value

    def read_byte_data(self, i2c_addr: int, register: int, force: bool | None = None) -> int:
        self._check(i2c_addr)
        raise OSError(5, "a PCF8574 has no registers")

    def write_byte_data(
        self, i2c_addr: int, register: int, value: int, force: bool | None = None
    ) -> None:
        self._check(i2c_addr)
        raise OSError(5, "a PCF8574 has no registers")

    def read_i2c_block_data(
        self, i2c_addr: int, register: int, length: int, force: bool | None = None
    ) -> list[int]:
        self._check(i2c_addr)
        raise OSError(5, "a PCF8574 has no registers")

    def write_i2c_block_data(
        self, i2c_addr: int, register: int, data: Sequence[int], force: bool | None = None
    ) -> None:
        self._check(i2c_addr)
        raise OSError(5, "a PCF8574 has no registers")

    def close(self) -> None:
        pass

    # -- the HD44780 side ---------------------------------------------------------------------

    @property
    def backlight(self) -> bool:
        return bool(self.port & self.pins.backlight)

    def _latch(self, port: int) -> None:
        nibble = (port >> self.pins.data_shift) & 0x0F
        rs = bool(port & self.pins.rs)
        if not self.four_bit:
            # 8-bit interface: D0-D3 are not wired, so the nibble is the instruction's top half.
            self._execute(nibble << 4, rs)
            return
        if self._high_nibble is None:
            self._high_nibble = nibble
            return
        value = (self._high_nibble << 4) | nibble
        self._high_nibble = None
        self._execute(value, rs)

    def _execute(self, value: int, rs: bool) -> None:
        if rs:
            self._write_data(value)
            return
        self.instructions.append(value)
        if value & 0x80:
            self.in_cgram, self.address_counter = False, value & 0x7F
        elif value & 0x40:
            self.in_cgram, self.address_counter = True, value & 0x3F
        elif value & 0x20:
            self.four_bit = not value & 0x10
            self.two_lines = bool(value & 0x08)
            self._high_nibble = None
        elif value & 0x08:
            self.display_on = bool(value & 0x04)
        elif value & 0x04:
            self.increment = bool(value & 0x02)
        elif value & 0x02:
            self.address_counter, self.in_cgram = 0, False
        elif value & 0x01:
            self.ddram = [0x20] * 0x80
            self.address_counter, self.in_cgram, self.increment = 0, False, True

    def _write_data(self, value: int) -> None:
        if self.in_cgram:
            self.cgram[self.address_counter] = value
            self.address_counter = (self.address_counter + 1) % 64
            return
        self.ddram[self.address_counter] = value
        step = 1 if self.increment else -1
        self.address_counter = (self.address_counter + step) % 0x80

    def glyph(self, code: int) -> tuple[int, ...]:
        """The 5x8 pixel rows of custom character ``code`` (0-7)."""
        return tuple(self.cgram[(code & 7) * 8 : (code & 7) * 8 + 8])

    def row_codes(self, row: int) -> list[int]:
        """The character codes shown on a row."""
        start = self.geometry.row_address(row)
        return self.ddram[start : start + self.geometry.columns]

    def lines(self) -> list[str]:
        """The text shown on each row (blank when the display is off)."""
        g = self.geometry
        rows = []
        for row in range(g.rows):
            start = g.row_address(row)
            chars = self.ddram[start : start + g.columns]
            rows.append("".join(chr(c) for c in chars) if self.display_on else " " * g.columns)
        return rows
