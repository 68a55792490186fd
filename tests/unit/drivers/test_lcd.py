"""The helper's LCD, read off the simulated HD44780 as a person would read it."""

from __future__ import annotations

import pytest

from drivers.bus import I2CBus
from drivers.errors import DeviceNotFound, HardwareFault
from drivers.lcd.hd44780 import LCD_16X2, LCD_20X4, Hd44780, LcdGeometry, lcd_text
from drivers.lcd.simulator import LcdBackpackSimulator
from drivers.lcd.status import StatusLcd


def no_wait(_s: float) -> None:
    pass


def open_lcd(geometry: LcdGeometry = LCD_16X2) -> tuple[Hd44780, LcdBackpackSimulator]:
    sim = LcdBackpackSimulator(geometry)
    assert isinstance(sim, I2CBus)
    return Hd44780(sim, geometry=geometry, sleep=no_wait), sim


def test_init_sequence_puts_the_lcd_in_4_bit_mode_on_and_clear() -> None:
    _lcd, sim = open_lcd()
    assert sim.four_bit and sim.two_lines and sim.display_on and sim.backlight
    assert sim.instructions[:3] == [0x30, 0x30, 0x30]  # the reset by instruction
    assert sim.lines() == [" " * 16] * 2


def test_16x2_shows_word_mode_and_intensity() -> None:
    lcd, sim = open_lcd()
    StatusLcd(lcd).update("knowledge", "both", intensity_ma=2.5, reading_speed_wpm=60)
    assert sim.lines() == ["knowledge       ", "B+A 60wpm 2.50mA"]
    StatusLcd(lcd).update("knowledge", "both", 2.5, faults=["overcurrent"])
    assert sim.lines()[1] == "FAULT overcurren"


def test_20x4_uses_rows_3_and_4_at_their_ddram_addresses() -> None:
    lcd, sim = open_lcd(LCD_20X4)
    StatusLcd(lcd).update("café", "braille", 1.25, faults=["electrode 3 open"], paused=True)
    assert sim.lines() == [
        "cafe                ",
        "Mode BRL PAUSE      ",
        "Intensity 1.25mA    ",
        "FAULT electrode 3 op",
    ]


def test_unchanged_rows_are_not_resent() -> None:
    lcd, sim = open_lcd()
    lcd.show(["one", "two"])
    before = sim.writes
    lcd.show(["one", "three"])
    per_row = 2 * 2 * (1 + 16)  # address + 16 characters, two nibbles, two writes each
    assert sim.writes - before == per_row
    assert sim.lines() == ["one             ", "three           "]


def test_close_blanks_and_switches_the_backlight_off() -> None:
    lcd, sim = open_lcd()
    lcd.show(["hello", ""])
    lcd.close()
    assert not sim.backlight and not sim.display_on
    assert sim.lines() == [" " * 16] * 2


def test_nothing_at_the_address_is_device_not_found() -> None:
    sim = LcdBackpackSimulator(address=0x3F)
    with pytest.raises(DeviceNotFound):
        Hd44780(sim, address=0x27, sleep=no_wait)
    lcd = Hd44780(sim, address=0x3F, sleep=no_wait)
    sim.address = 0x20  # unplugged mid-session
    with pytest.raises(HardwareFault):
        lcd.write_line(0, "x")


def test_lcd_text_keeps_what_the_rom_shows() -> None:
    assert lcd_text("naïve – ok") == "naive ? ok"
    with pytest.raises(ValueError):
        LcdGeometry(40, 1)


def decode_glyph(rows: tuple[int, ...]) -> int:
    """Read a braille cell back off a 5x8 custom character, as a person would see the dots."""
    from drivers.cells import cell_from_dots
    from drivers.lcd.hd44780 import DOT_PIXELS

    return cell_from_dots(d for d, (r, bit) in DOT_PIXELS.items() if rows[r] & (1 << bit))


def test_20x4_draws_the_words_braille_as_dots() -> None:
    lcd, sim = open_lcd(LCD_20X4)
    cells = (0x20, 0x2E)  # ⠠⠮ "The"
    StatusLcd(lcd).update("The", "both", 2.0, reading_speed_wpm=60, cells=cells)
    codes = sim.row_codes(1)
    assert codes[:2] == [0, 1] and all(c == 0x20 for c in codes[2:])
    assert [decode_glyph(sim.glyph(c)) for c in codes[:2]] == list(cells)
    lines = sim.lines()
    assert lines[0].startswith("The") and lines[2] == "B+A 2.00mA 60wpm    "
    assert lines[3].startswith("OK")


def test_only_eight_different_cells_fit_in_cgram() -> None:
    lcd, sim = open_lcd(LCD_20X4)
    cells = list(range(1, 11))  # ten different cells
    assert lcd.write_cells(1, cells) == 8
    assert [decode_glyph(sim.glyph(c)) for c in sim.row_codes(1)[:8]] == cells[:8]
    lcd.write_cells(1, [5, 5, 5])  # a repeated cell takes one slot
    assert sim.row_codes(1)[:3] == [0, 0, 0]
    assert decode_glyph(sim.glyph(0)) == 5


def test_a_new_word_with_the_same_slots_redraws_through_cgram() -> None:
    lcd, sim = open_lcd(LCD_20X4)
    lcd.write_cells(1, [0x01])  # a
    lcd.write_line(0, "a")
    lcd.write_cells(1, [0x03])  # b: same code 0 on the row, new dots in CGRAM
    assert sim.row_codes(1)[0] == 0 and decode_glyph(sim.glyph(0)) == 0x03
    assert sim.lines()[0].startswith("a")
