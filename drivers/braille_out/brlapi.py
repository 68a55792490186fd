"""Any refreshable braille display that BRLTTY drives, through BrlAPI (Debian's python3-brlapi).

The presenter's cells (liblouis, in context) are written as dots, so the display shows exactly
what the glove would give, padded or cut to the display's width; the display's panning and line
keys come back as reading commands. Without a running brltty, ``check()`` is false.
"""

from __future__ import annotations

import importlib
import importlib.util
import logging
import os
import stat
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from drivers.braille_out.base import BrailleOutput
from drivers.cells import Cell, check_cell
from drivers.errors import DeviceNotFound, MissingDriverDependency

log = logging.getLogger(__name__)

SOCKET_DIR = Path("/var/lib/BrlAPI")  # brltty's BRLAPI_SOCKETPATH on Debian

# BrlAPI command -> presenter command. Pan keys step words; line keys step lines.
COMMANDS: dict[str, str] = {
    "KEY_CMD_FWINLT": "previous_word",
    "KEY_CMD_FWINRT": "next_word",
    "KEY_CMD_LNUP": "previous_line",
    "KEY_CMD_LNDN": "next_line",
    "KEY_CMD_ROUTE": "repeat_word",
    "KEY_CMD_HOME": "repeat_word",
}


def _socket_for_host(host: str | None) -> Path | None:
    """The local socket a BrlAPI host name means (":0" -> /var/lib/BrlAPI/0), None if remote."""
    host = host or os.environ.get("BRLAPI_HOST") or ":0"
    if not host.startswith(":"):
        return None
    return SOCKET_DIR / (host[1:] or "0")


def _brlapi() -> Any:
    try:
        return importlib.import_module("brlapi")
    except ImportError as exc:
        raise MissingDriverDependency("BrlAPI is missing: install Debian's python3-brlapi") from exc


class BrlapiBraille(BrailleOutput):
    """A braille display through brltty's BrlAPI."""

    name = "brlapi"
    description = "refreshable braille display (BRLTTY/BrlAPI)"
    cells_at_once = None

    def __init__(self, connection: Any | None = None, host: str | None = None) -> None:
        module = _brlapi()
        self._keys = {getattr(module, k): v for k, v in COMMANDS.items() if hasattr(module, k)}
        self._module = module
        if connection is None:
            try:
                connection = module.Connection(host)
            except Exception as exc:  # brlapi.ConnectionError and socket errors
                raise DeviceNotFound(f"no braille display: brltty did not answer ({exc})") from exc
        self._conn = connection
        try:
            self._conn.enterTtyModeWithPath()
        except Exception as exc:  # brlapi.OperationError: another client holds the display
            raise DeviceNotFound(f"braille display busy: {exc}") from exc
        width, _height = self._conn.displaySize
        if width <= 0:
            raise DeviceNotFound("brltty reports a display of no cells")
        self.cell_count = int(width)
        self._tty_held = True

    @classmethod
    def check(cls) -> bool:
        if importlib.util.find_spec("brlapi") is None:
            return False
        sock = _socket_for_host(None)
        if sock is None:
            return True  # a remote BrlAPI host was named; only connecting would tell
        try:
            return stat.S_ISSOCK(sock.stat().st_mode)
        except OSError:
            return False

    def show(self, cells: Sequence[Cell], text: str | None = None) -> None:
        width = self.cell_count or 0
        row = [check_cell(c) for c in cells][:width]
        row += [0] * (width - len(row))
        # BrlAPI's dot bits are ISO 11548-1's (DOT1 = bit 0), the same as our cells.
        self._conn.writeDots(bytes(row))

    def read_command(self, timeout_s: float = 0.0) -> str | None:
        code = self._conn.readKeyWithTimeout(round(timeout_s * 1000))
        if code is None:
            return None
        key = self._module.expandKeyCode(code)
        if key["type"] != self._module.KEY_TYPE_CMD:
            return None
        block = key["command"] & self._module.KEY_CMD_BLK_MASK
        command = self._keys.get(block) or self._keys.get(key["command"])
        if command is None:
            log.debug("braille display key %s has no reading command", key)
        return command

    def close(self) -> None:
        if not getattr(self, "_tty_held", False):
            return
        try:
            self.clear()
            self._conn.leaveTtyMode()
        finally:
            self._tty_held = False
            self._conn.closeConnection()
