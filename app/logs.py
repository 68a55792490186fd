"""Logging to a file under the platform's log dir; never to the terminal or the TUI.

The log names the files a person read and the errors they met, so it is created 0600 whatever
the umask (rotated files keep that mode), and a file name that is not UTF-8 is written with
``\\xff`` escapes instead of making the logging module print its own traceback.
"""

from __future__ import annotations

import contextlib
import logging
import logging.handlers
import os

from app import paths

_configured = False


class PrivateRotatingFileHandler(logging.handlers.RotatingFileHandler):
    """A rotating log whose every file is only its owner's (0600)."""

    def _open(self):  # type: ignore[no-untyped-def]  # a text stream, as the base's
        fd = os.open(self.baseFilename, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o600)
        # An old log from before keeps no wider bits; someone else's file can still be written.
        with contextlib.suppress(OSError):
            os.fchmod(fd, 0o600)
        return open(fd, "a", encoding=self.encoding, errors=self.errors)


def configure(verbose: bool = False) -> None:
    global _configured
    if _configured:
        return
    root = logging.getLogger()
    root.setLevel(logging.DEBUG if verbose else logging.INFO)
    try:
        handler: logging.Handler = PrivateRotatingFileHandler(
            paths.log_dir() / "fingereye.log",
            maxBytes=2_000_000,
            backupCount=3,
            encoding="utf-8",
            errors="backslashreplace",
        )
    except OSError:
        handler = logging.NullHandler()  # an unwritable log dir must not stop reading
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    root.handlers[:] = [handler]
    _configured = True
