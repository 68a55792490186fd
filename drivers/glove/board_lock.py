"""One holder of a glove board at a time: the glove service, or a maintenance command.

The glove service alone drives the board while readers read. ``glove calibrate-hv`` and
``glove selftest`` on a real bus need the board to themselves (they disarm it, withhold
heartbeats and sweep the converter), so both sides take the same advisory lock, a file beside the
service's socket, before they touch the bus: a service cannot start while a self-test runs, and a
self-test is refused while the service runs. The kernel drops the lock when its holder dies, so
a crash never leaves the board locked.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
from collections.abc import Iterator
from pathlib import Path

from drivers.glove.errors import GloveError


class BoardInUse(GloveError):
    """Someone else holds the board (the glove service, or a self-test)."""


def lock_path_for(socket_path: Path) -> Path:
    return socket_path.with_name(socket_path.name + ".lock")


class BoardLock:
    """The board's lock, held until :meth:`release` (or the holder's death)."""

    def __init__(self, socket_path: Path, holder: str) -> None:
        path = lock_path_for(socket_path)
        path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
        flags = os.O_RDWR | os.O_CREAT | os.O_CLOEXEC | os.O_NOFOLLOW
        fd = os.open(path, flags, 0o600)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            other = _read_holder(fd)
            os.close(fd)
            raise BoardInUse(f"the glove is in use by {other or 'another program'}") from None
        except BaseException:
            os.close(fd)
            raise
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{holder} (pid {os.getpid()})\n".encode(), 0)
        self._fd: int | None = fd

    def release(self) -> None:
        fd, self._fd = self._fd, None
        if fd is not None:
            with contextlib.suppress(OSError):
                os.ftruncate(fd, 0)
            os.close(fd)  # closing the descriptor drops the lock


@contextlib.contextmanager
def hold_board(socket_path: Path, holder: str) -> Iterator[None]:
    """Hold the board for the ``with`` block (``BoardInUse`` when someone else does)."""
    lock = BoardLock(socket_path, holder)
    try:
        yield
    finally:
        lock.release()


def _read_holder(fd: int) -> str:
    try:
        return os.pread(fd, 200, 0).decode("utf-8", "replace").strip()
    except OSError:
        return ""
