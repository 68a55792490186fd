"""Braille outputs: what reaches a BRLTTY display's cells, its keys, and choosing an output."""

from __future__ import annotations

import io
import json
import stat
import sys
import types
from collections.abc import Sequence

import pytest

from drivers.braille_out import select
from drivers.braille_out.base import BrailleOutput, NullBraille, RecordingBraille
from drivers.braille_out.brlapi import SOCKET_DIR, BrlapiBraille
from drivers.errors import DeviceNotFound, DriverError

brlapi = pytest.importorskip("brlapi")


class FakeConnection:
    """What brlapi.Connection offers, for a 20-cell display with a queue of key presses."""

    def __init__(self, width: int = 20, keys: Sequence[int] = (), busy: bool = False) -> None:
        self.displaySize = (width, 1)
        self.keys = list(keys)
        self.written: list[bytes] = []
        self.in_tty = False
        self.closed = False
        self.busy = busy

    def enterTtyModeWithPath(self, path: object = None) -> None:
        if self.busy:
            raise brlapi.OperationError("tty busy")
        self.in_tty = True

    def leaveTtyMode(self) -> None:
        self.in_tty = False

    def writeDots(self, dots: bytes) -> None:
        assert len(dots) == self.displaySize[0]  # BrlAPI wants exactly one byte per cell
        self.written.append(bytes(dots))

    def readKeyWithTimeout(self, timeout_ms: int = -1) -> int | None:
        return self.keys.pop(0) if self.keys else None

    def closeConnection(self) -> None:
        self.closed = True


def cmd(command: int, argument: int = 0) -> int:
    return int(brlapi.KEY_TYPE_CMD | command | argument)


def test_display_shows_the_cells_padded_to_its_width() -> None:
    conn = FakeConnection(width=20)
    display = BrlapiBraille(connection=conn)
    assert display.cell_count == 20 and display.cells_at_once is None
    display.show([0x20, 0x2E], "The")
    assert conn.written[-1] == bytes([0x20, 0x2E] + [0] * 18)
    display.show(list(range(1, 30)))  # longer than the display: cut, never wrapped
    assert conn.written[-1] == bytes(range(1, 21))
    display.close()
    assert conn.written[-1] == bytes(20)  # left blank
    assert not conn.in_tty and conn.closed


def test_panning_and_line_keys_come_back_as_reading_commands() -> None:
    keys = [
        cmd(brlapi.KEY_CMD_FWINRT),
        cmd(brlapi.KEY_CMD_FWINLT),
        cmd(brlapi.KEY_CMD_LNDN),
        cmd(brlapi.KEY_CMD_ROUTE, 5),
        cmd(brlapi.KEY_CMD_HELP),
    ]
    display = BrlapiBraille(connection=FakeConnection(keys=keys))
    got = [display.read_command(0.01) for _ in range(6)]
    assert got == ["next_word", "previous_word", "next_line", "repeat_word", None, None]


def test_a_busy_or_absent_display_is_a_device_error() -> None:
    with pytest.raises(DeviceNotFound):
        BrlapiBraille(connection=FakeConnection(busy=True))
    with pytest.raises(DeviceNotFound):
        BrlapiBraille(connection=FakeConnection(width=0))


def test_check_is_false_without_a_running_brltty() -> None:
    sock = SOCKET_DIR / "0"
    running = sock.exists() and stat.S_ISSOCK(sock.stat().st_mode)
    assert BrlapiBraille.check() is running
    if not running:
        with pytest.raises(DriverError):
            select.open_braille("brlapi")


def test_priority_picks_none_here_and_glove_first_when_present(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(BrlapiBraille, "check", classmethod(lambda cls: False))
    if "drivers.braille_out.glove" not in sys.modules:
        assert isinstance(select.open_braille(), NullBraille)

    class FakeGlove(RecordingBraille):
        name = "glove"
        description = "electrotactile glove"

        def __init__(self, **options: object) -> None:
            super().__init__(cells_at_once=1)
            self.options = options

        @classmethod
        def check(cls) -> bool:
            return True

    module = types.ModuleType("drivers.braille_out.glove")
    module.GloveBraille = FakeGlove  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "drivers.braille_out.glove", module)
    chosen = select.open_braille(bus="fake")
    assert isinstance(chosen, FakeGlove) and chosen.options == {"bus": "fake"}
    assert chosen.cells_at_once == 1
    names = {s.name: s.available for s in select.survey()}
    assert names["glove"] is True and names["none"] is True and names["brlapi"] is False


def test_a_glove_that_fails_to_open_falls_back(monkeypatch: pytest.MonkeyPatch) -> None:
    class BrokenGlove(BrailleOutput):
        name = "glove"

        def __init__(self) -> None:
            raise DeviceNotFound("no glove on I2C bus 1")

        @classmethod
        def check(cls) -> bool:
            return True

        def show(self, cells: Sequence[int], text: str | None = None) -> None:
            raise AssertionError

    module = types.ModuleType("drivers.braille_out.glove")
    module.GloveBraille = BrokenGlove  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "drivers.braille_out.glove", module)
    monkeypatch.setattr(BrlapiBraille, "check", classmethod(lambda cls: False))
    assert isinstance(select.open_braille(), NullBraille)
    with pytest.raises(DriverError):
        select.open_braille("nonsense")


def test_recording_braille_writes_json_lines_and_checks_cells() -> None:
    stream = io.StringIO()
    rec = RecordingBraille(stream, cells_at_once=1)
    rec.show([0x01], "a")
    rec.clear()
    lines = [json.loads(x) for x in stream.getvalue().splitlines()]
    assert [x["cells"] for x in lines] == [[1], []] and lines[0]["text"] == "a"
    with pytest.raises(ValueError):
        rec.show([256])
