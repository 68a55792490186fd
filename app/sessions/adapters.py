"""Glue that puts a reading session in the log without the reading code knowing about it."""

from __future__ import annotations

import contextlib
import logging
import os
import platform
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from app.sessions import events as ev
from app.sessions.notify import announce_log_events
from app.sessions.writer import SessionHandle, SessionLog
from drivers.braille_out.base import BrailleOutput
from drivers.cells import Cell
from drivers.speech.base import SpeechOutput

logger = logging.getLogger(__name__)


class LoggingBraille(BrailleOutput):
    """A braille output that also logs each word it shows (then passes it on unchanged)."""

    name = "logging"

    def __init__(self, inner: BrailleOutput, session: SessionHandle) -> None:
        self.inner = inner
        self.session = session
        self.description = inner.description

    @classmethod
    def check(cls) -> bool:
        return True

    def show(self, cells: Sequence[Cell], text: str | None = None) -> None:
        self.inner.show(cells, text)  # the user first; the log never delays a cell
        if cells and text and not self.session.ended:
            self.session.record(ev.WordPresented(text, tuple(cells)))

    def clear(self) -> None:
        self.inner.clear()

    def close(self) -> None:
        self.inner.close()


@contextlib.contextmanager
def logged_session(
    db_path: str | os.PathLike[str],
    user: str,
    profile: dict[str, Any],
    mode: str,
    speech: SpeechOutput | None = None,
    device_id: str | None = None,
    on_event: Callable[[ev.LogEvent], None] | None = None,
) -> Iterator[SessionHandle]:
    """A session from start to end: "ended", "interrupted" (Ctrl-C) or "error: ..."."""
    listener = announce_log_events(speech, on_event) if speech is not None else on_event
    log = SessionLog(db_path, on_event=listener)
    session = log.start(
        ev.SessionStart(user, device_id or f"host:{platform.node()}", profile, mode)
    )
    reason = "ended"
    try:
        yield session
    except KeyboardInterrupt:
        reason = "interrupted"
        raise
    except BaseException as exc:
        reason = f"error: {type(exc).__name__}"
        raise
    finally:
        if not session.ended:
            session.end(reason)
        if not log.close():
            # The user has been told (spoken) already; the log file says what was lost.
            logger.error("session of %s closed with records that could not be saved", user)
