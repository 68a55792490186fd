"""Telling the user about the log: its events spoken, once per problem, never interrupting."""

from __future__ import annotations

import logging
from collections.abc import Callable

from app.sessions import events as ev
from drivers.speech.base import SpeechOutput

log = logging.getLogger(__name__)

SPOKEN: dict[type[ev.LogEvent], str] = {
    ev.LogDiskFull: "Warning: the disk is full. Reading goes on, but this session is not being "
    "saved. Please tell your clinician.",
    ev.LogWriteFailed: "Warning: this session cannot be saved right now. Reading goes on.",
    ev.LogRecovered: "The session is being saved again.",
    ev.LogRecordsDropped: "Some session records were lost.",
}


def announce_log_events(
    speech: SpeechOutput, also: Callable[[ev.LogEvent], None] | None = None
) -> Callable[[ev.LogEvent], None]:
    """An ``on_event`` callback for :class:`SessionLog` that speaks each problem once.

    ``also`` gets every event too (the TUI posts it as a message to show it on screen).
    """
    said: set[type[ev.LogEvent]] = set()

    def on_event(event: ev.LogEvent) -> None:
        kind = type(event)
        if kind is ev.LogRecovered:
            said.clear()  # a new failure after recovery is worth saying again
        if kind not in said and kind in SPOKEN:
            if kind is not ev.LogRecovered:
                said.add(kind)
            # No interrupt: the word being read aloud finishes, then the warning.
            speech.speak(SPOKEN[kind], interrupt=False)
        if also is not None:
            also(event)

    return on_event
