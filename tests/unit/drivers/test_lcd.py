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
