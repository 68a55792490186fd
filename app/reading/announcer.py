"""Self-voicing: announcements spoken through a SpeechOutput on their own thread.

Rendering speech takes tens of milliseconds, so the UI thread only queues text. An answer to a key
(``say``, the default) replaces the answers not yet spoken and cuts off the one playing, as a
screen reader does; news nobody asked for (``say(..., interrupt=False)``: the page is ready, an
error) waits its turn and is never dropped by a later answer.
"""

from __future__ import annotations

import logging
import threading
import time

from drivers.speech.base import SpeechOutput

log = logging.getLogger(__name__)


class Announcer:
    def __init__(self, speech: SpeechOutput, enabled: bool = True) -> None:
        self.speech = speech
        self.enabled = enabled
        self.said: list[str] = []  # every announcement handed to the speech output, in order
        self._cv = threading.Condition()
        self._pending: list[tuple[str, bool]] = []
        self._busy = False
        self._closed = False
        self._thread = threading.Thread(target=self._loop, name="announcer", daemon=True)
        self._thread.start()

    def say(self, text: str, interrupt: bool = True) -> None:
        """Speak ``text`` soon; by default interrupting whatever is being announced."""
        if not self.enabled or not text:
            return
        with self._cv:
            if interrupt:
                news = [item for item in self._pending if not item[1]]
                self._pending = [(text, True), *news]
            else:
                self._pending.append((text, False))
            self._cv.notify_all()
        if interrupt:
            self.speech.stop()  # cut off the current utterance now, not after rendering the next

    def silence(self) -> None:
        with self._cv:
            self._pending = []
        self.speech.stop()

    def idle(self, timeout_s: float = 5.0) -> bool:
        """Wait until every queued announcement has been handed to the speech output."""
        deadline = time.monotonic() + timeout_s
        with self._cv:
            while self._pending or self._busy:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return False
                self._cv.wait(remaining)
        return True

    def _loop(self) -> None:
        while True:
            with self._cv:
                while not self._pending and not self._closed:
                    self._cv.wait()
                if self._closed:
                    return
                text, interrupt = self._pending.pop(0)
                self._busy = True
            try:
                self.speech.speak(text, interrupt=interrupt)
                self.said.append(text)
            except Exception:  # a failing synthesiser must not take the interface down
                log.exception("announcement failed: %r", text)
            finally:
                with self._cv:
                    self._busy = False
                    self._cv.notify_all()

    def close(self) -> None:
        with self._cv:
            self._closed = True
            self._pending = []
            self._cv.notify_all()
        self._thread.join(timeout=2.0)
