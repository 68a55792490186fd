"""The voice seam the TUI and the plain mode use: push-to-talk and closing.

:class:`app.voice.control.VoiceControl` is the real one (the voice listener on the
microphone); the app runs without one (no voice) as well.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Protocol, runtime_checkable


@runtime_checkable
class VoiceSeam(Protocol):
    def start(
        self, notify: Callable[[str], None], decoder_after: threading.Event | None = None
    ) -> None:
        """Start listening in the background (loading the recogniser takes a moment);
        ``notify`` says news to the user (no microphone) from any thread; the recogniser
        loads once ``decoder_after`` is set (at once without it)."""
        ...

    def push_to_talk(self) -> str | None:
        """Listen for the next command; returns what to tell the user when it cannot."""
        ...

    def close(self) -> None: ...
