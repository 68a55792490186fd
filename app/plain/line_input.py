"""The plain mode's input line: keys decoded, the line kept intact while output arrives.

On a terminal the line is read key by key (cbreak mode: Control C still interrupts): printable
keys edit the line, Enter hands it over, Backspace, Left, Right, Home, End edit it, Up and Down
recall earlier lines, and the function keys and Control X come at once as commands, with no Enter
(Control X and F12: the emergency stop, even in the middle of a word). Output printed while the
user types goes above the line, and the line is written again below it (as readline does), so a
word arriving never lands inside what is being typed.

Without a terminal (a pipe, a script) lines are read whole; escape codes and control characters in
them are decoded the same way (``\\x18`` is the emergency stop, ``\\x1bOP`` is F1).
"""

from __future__ import annotations

import contextlib
import os
import select
import sys
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TextIO

PROMPT = "> "

#: Escape sequences (xterm, VT100 and the Linux console) -> the key map's key names.
ESCAPES: dict[str, str] = {
    "\x1bOP": "f1",
    "\x1bOQ": "f2",
    "\x1bOR": "f3",
    "\x1bOS": "f4",
    "\x1b[11~": "f1",
    "\x1b[12~": "f2",
    "\x1b[13~": "f3",
    "\x1b[14~": "f4",
    "\x1b[[A": "f1",
    "\x1b[[B": "f2",
    "\x1b[[C": "f3",
    "\x1b[[D": "f4",
    "\x1b[[E": "f5",
    "\x1b[15~": "f5",
    "\x1b[17~": "f6",
    "\x1b[18~": "f7",
    "\x1b[19~": "f8",
    "\x1b[20~": "f9",
    "\x1b[21~": "f10",
    "\x1b[23~": "f11",
    "\x1b[24~": "f12",
    "\x1b[A": "up",
    "\x1b[B": "down",
    "\x1b[C": "right",
    "\x1b[D": "left",
    "\x1bOA": "up",
    "\x1bOB": "down",
    "\x1bOC": "right",
    "\x1bOD": "left",
    "\x1b[H": "home",
    "\x1b[F": "end",
    "\x1b[1~": "home",
    "\x1b[4~": "end",
    "\x1b[3~": "delete",
}
CONTROLS: dict[str, str] = {
    "\x18": "ctrl+x",
    "\x11": "ctrl+q",
    "\x1b": "escape",
    "\x06": "ctrl+f",
}


@dataclass(frozen=True)
class Entry:
    """What the user gave: a typed line (``text``) or a key acting at once (``key``)."""

    text: str = ""
    key: str = ""
    together: bool = False  # typed together with the entry before (pasted, or typed ahead)


def decode_line(raw: str) -> list[Entry]:
    """A line read whole, its escape codes and control keys split out as keys."""
    out: list[Entry] = []
    text = ""
    i = 0
    while i < len(raw):
        matched = False
        if raw[i] == "\x1b":
            for seq in sorted(ESCAPES, key=len, reverse=True):
                if raw.startswith(seq, i):
                    out.append(Entry(key=ESCAPES[seq]))
                    i += len(seq)
                    matched = True
                    break
        if not matched and raw[i] in CONTROLS:
            out.append(Entry(key=CONTROLS[raw[i]]))
            i += 1
            matched = True
        if not matched:
            if raw[i].isprintable():
                text += raw[i]
            i += 1
    if text.strip():
        out.append(Entry(text=text.strip()))
    return out


class LineInput:
    """Reads entries from a terminal key by key, or from a pipe line by line."""

    def __init__(self, stdin: TextIO, stdout: TextIO, on_key_typed: Callable[[], None]) -> None:
        self.stdin = stdin
        self.stdout = stdout
        self.on_key_typed = on_key_typed  # a key was pressed: long speech stops (screen readers)
        self.buffer = ""
        self.cursor = 0
        self.history: list[str] = []
        self._recall = 0
        self._lock = threading.RLock()
        self._fd = stdin.fileno() if hasattr(stdin, "fileno") else -1
        try:
            self.interactive = self._fd >= 0 and os.isatty(self._fd) and stdout.isatty()
        except (OSError, ValueError):
            self.interactive = False
        self._pending: list[Entry] = []
        self._burst = False  # more keys were waiting when the last one was read
        self._last_entry_s = 0.0

    # -- output that keeps the line -----------------------------------------------------------

    def write_line(self, text: str) -> None:
        """Print ``text`` on a line of its own above the input line, then the line again."""
        with self._lock:
            if self.interactive:
                self.stdout.write("\r\x1b[K" + text + "\n" + self._shown())
            else:
                self.stdout.write(text + "\n")
            self.stdout.flush()

    def _shown(self) -> str:
        back = len(self.buffer) - self.cursor
        return PROMPT + self.buffer + (f"\x1b[{back}D" if back else "")

    def _redraw(self) -> None:
        with self._lock:
            self.stdout.write("\r\x1b[K" + self._shown())
            self.stdout.flush()

    # -- input --------------------------------------------------------------------------------

    @contextlib.contextmanager
    def terminal(self) -> Iterator[None]:
        """cbreak mode for the run (keys one by one, no echo); the terminal restored after."""
        if not self.interactive:
            yield
            return
        import termios
        import tty

        saved = termios.tcgetattr(self._fd)
        try:
            tty.setcbreak(self._fd)
            # Control Q is the quit key, not the terminal's XON (flow control off, as editors do).
            mode = termios.tcgetattr(self._fd)
            mode[0] &= ~termios.IXON
            termios.tcsetattr(self._fd, termios.TCSANOW, mode)
            self._redraw()
            yield
        finally:
            termios.tcsetattr(self._fd, termios.TCSADRAIN, saved)
            self.stdout.write("\n")
            self.stdout.flush()

    def read(self) -> Entry | None:
        """The next entry; None at the end of input."""
        if self._pending:
            return self._pending.pop(0)
        if not self.interactive:
            raw = self.stdin.readline()
            if not raw:
                return None
            entries = decode_line(raw.rstrip("\n"))
            together = self._ready()
            if not entries:
                return Entry(text="")
            first, *rest = entries
            self._pending.extend(Entry(e.text, e.key, together=True) for e in rest)
            return Entry(first.text, first.key, together=together or first.together)
        return self._read_keys()

    def _ready(self) -> bool:
        """More input is waiting already (typed together)."""
        try:
            return bool(select.select([self.stdin], [], [], 0)[0])
        except (OSError, ValueError):
            return False

    def _getch(self) -> str:
        data = os.read(self._fd, 1)
        if not data:
            return ""
        b = data[0]
        need = 0 if b < 0x80 else 1 if b >> 5 == 0b110 else 2 if b >> 4 == 0b1110 else 3
        for _ in range(need):
            data += os.read(self._fd, 1)
        return data.decode("utf-8", errors="replace")

    def _escape(self) -> str:
        """The rest of an escape sequence (ESC alone is Escape)."""
        seq = "\x1b"
        while True:
            r, _, _ = select.select([self._fd], [], [], 0.05)
            if not r:
                return seq
            seq += self._getch()
            if seq in ESCAPES:
                return seq
            if len(seq) >= 2 and seq[1] not in "[O":
                return seq
            if len(seq) > 2 and (seq[-1].isalpha() or seq[-1] == "~") and seq != "\x1b[[":
                return seq

    def _read_keys(self) -> Entry | None:
        while True:
            ch = self._getch()
            if ch == "":
                return None
            if not self._burst:  # a key after a pause stops the speech; a burst's keys do not
                self.on_key_typed()
            together = self._burst = self._ready()
            if ch == "\x1b":
                seq = self._escape()
                key = ESCAPES.get(seq, "escape" if seq == "\x1b" else "")
                entry = self._edit_key(key, seq)
                if entry is not None:
                    return entry
                continue
            if ch in CONTROLS:
                return Entry(key=CONTROLS[ch])
            if ch == "\x04" and not self.buffer:  # Control D on an empty line: end of input
                return None
            if ch in ("\r", "\n"):
                return self._take_line(together)
            if ch in ("\x7f", "\x08"):
                if self.cursor:
                    self.buffer = self.buffer[: self.cursor - 1] + self.buffer[self.cursor :]
                    self.cursor -= 1
                self._redraw()
                continue
            if ch == "\x15":  # Control U: clear the line
                self.buffer, self.cursor = "", 0
                self._redraw()
                continue
            if ch.isprintable():
                self.buffer = self.buffer[: self.cursor] + ch + self.buffer[self.cursor :]
                self.cursor += 1
                self._redraw()

    def _take_line(self, together: bool) -> Entry:
        with self._lock:
            text = self.buffer.strip()
            self.stdout.write("\r\x1b[K" + PROMPT + self.buffer + "\n")
            self.buffer, self.cursor = "", 0
            self.stdout.write(self._shown())
            self.stdout.flush()
        if text:
            self.history.append(text)
        self._recall = len(self.history)
        return Entry(text=text, together=together)

    def _edit_key(self, key: str, seq: str) -> Entry | None:
        """Editing keys change the line; the others are commands (None: keep reading)."""
        if key == "left":
            self.cursor = max(0, self.cursor - 1)
        elif key == "right":
            self.cursor = min(len(self.buffer), self.cursor + 1)
        elif key == "home":
            self.cursor = 0
        elif key == "end":
            self.cursor = len(self.buffer)
        elif key == "delete":
            self.buffer = self.buffer[: self.cursor] + self.buffer[self.cursor + 1 :]
        elif key in ("up", "down"):
            if not self.history:
                return Entry(key=key)  # nothing to recall: say so
            step = -1 if key == "up" else 1
            self._recall = max(0, min(len(self.history), self._recall + step))
            self.buffer = self.history[self._recall] if self._recall < len(self.history) else ""
            self.cursor = len(self.buffer)
        elif key:
            return Entry(key=key)
        else:
            return Entry(key="unknown:" + seq.replace("\x1b", "Escape "))
        self._redraw()
        return None


def stdin_is_terminal() -> bool:
    return sys.stdin.isatty()
