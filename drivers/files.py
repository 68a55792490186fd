"""Reading a user's input file safely: regular files only, sizes capped, names shown printably.

Every input a person hands the program (a page image, a recording, a profile) is opened here, so
a FIFO named ``page.png`` cannot block a read forever, a link to ``/dev/zero`` cannot fill the
memory, and a file name that is not UTF-8 or is 10,000 characters long still gives one readable
line. Errors are :class:`InputFileError` with that line; each package re-raises its own kind.
"""

from __future__ import annotations

import io
import os
import stat
from typing import BinaryIO

from drivers.errors import DriverError

NAME_CHARS = 120
VALUE_CHARS = 80


class InputFileError(DriverError):
    """An input file that is missing, unreadable, not a regular file or too large."""


def shorten(text: str, limit: int = VALUE_CHARS) -> str:
    """``text`` printable on one line and at most about ``limit`` characters."""
    clean = text.encode("utf-8", "backslashreplace").decode("utf-8")
    clean = "".join(c if c.isprintable() else repr(c)[1:-1] for c in clean)
    if len(clean) <= limit:
        return clean
    keep = max(8, limit - 20)
    return f"{clean[:keep]}… ({len(text)} characters)"


def shown(path: str | bytes | os.PathLike[str] | os.PathLike[bytes]) -> str:
    """A file name as a message shows it: bytes that are not UTF-8 as ``\\xff``, long ones cut."""
    raw = os.fsencode(path)
    return shorten(raw.decode("utf-8", "backslashreplace"), NAME_CHARS)


def _megabytes(n: int) -> str:
    return f"{n / 1_000_000:.1f} MB" if n >= 100_000 else f"{n} bytes"


def open_regular(
    path: str | os.PathLike[str], what: str = "file", max_bytes: int | None = None
) -> BinaryIO:
    """Open a regular file for reading (a link to one is fine), or raise saying why not.

    Args:
        path: the file a user named.
        what: what it should be, for the message ("image", "recording", "profile").
        max_bytes: refuse a file larger than this.
    """
    name = shown(path)
    try:
        st = os.stat(path)  # first without opening: opening a device can itself do something
    except FileNotFoundError:
        raise InputFileError(f"no such {what}: {name}") from None
    except OSError as exc:
        raise InputFileError(f"cannot read {name}: {exc.strerror or exc}") from None
    _check_kind(st, name, what, max_bytes)
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        raise InputFileError(f"cannot read {name}: {exc.strerror or exc}") from None
    try:
        # Again on what was opened: the name may have been swapped for a FIFO in between.
        _check_kind(os.fstat(fd), name, what, max_bytes)
        os.set_blocking(fd, True)
    except BaseException:
        os.close(fd)
        raise
    return io.open(fd, "rb")  # noqa: UP020 (an fd, not a path)


def read_regular(path: str | os.PathLike[str], what: str, max_bytes: int) -> bytes:
    """The bytes of a regular file of at most ``max_bytes`` (see :func:`open_regular`)."""
    name = shown(path)
    with open_regular(path, what, max_bytes) as f:
        try:
            data = f.read(max_bytes + 1)
        except OSError as exc:
            raise InputFileError(f"cannot read {name}: {exc.strerror or exc}") from None
    if len(data) > max_bytes:  # it grew while we read it
        raise InputFileError(_too_large(name, what, len(data), max_bytes))
    return data


def _too_large(name: str, what: str, size: int, max_bytes: int) -> str:
    return f"{name} is {_megabytes(size)}, more than the {_megabytes(max_bytes)} a {what} may be"


def _check_kind(st: os.stat_result, name: str, what: str, max_bytes: int | None) -> None:
    mode = st.st_mode
    if stat.S_ISDIR(mode):
        raise InputFileError(f"{name} is a folder, not a {what}")
    if not stat.S_ISREG(mode):
        kind = (
            "a FIFO" if stat.S_ISFIFO(mode) else "a socket" if stat.S_ISSOCK(mode) else "a device"
        )
        raise InputFileError(f"{name} is {kind}, not a regular file: only files are read")
    if max_bytes is not None and st.st_size > max_bytes:
        raise InputFileError(_too_large(name, what, st.st_size, max_bytes))
