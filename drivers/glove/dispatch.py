"""Event delivery to listeners: a queue and one thread, so a slow listener never delays the
heartbeat; without a thread (tests in simulated time) events are delivered by ``flush()``."""

from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Callable

from drivers.glove.events import GloveEvent

log = logging.getLogger(__name__)
Listener = Callable[[GloveEvent], None]


class EventDispatcher:
    def __init__(self) -> None:
        self._queue: queue.SimpleQueue[GloveEvent | None] = queue.SimpleQueue()
        self._listeners: list[Listener] = []
        self._thread: threading.Thread | None = None
        self._emitted = 0
        self._delivered = 0
        self._done = threading.Condition()

    def add(self, callback: Listener) -> None:
        self._listeners.append(callback)

    def remove(self, callback: Listener) -> None:
        if callback in self._listeners:
            self._listeners.remove(callback)

    def emit(self, event: GloveEvent) -> None:
        with self._done:
            self._emitted += 1
        self._queue.put(event)

    def drain(self, timeout_s: float = 1.0) -> bool:
        """Wait until every event emitted so far has been delivered (False on a timeout)."""
        if self._thread is None or self._thread is threading.current_thread():
            self.flush()
            return True
        with self._done:
            target = self._emitted
            return self._done.wait_for(lambda: self._delivered >= target, timeout_s)

    def start(self) -> None:
        self._thread = threading.Thread(target=self._loop, name="glove-events", daemon=True)
        self._thread.start()

    def stop(self, timeout_s: float = 2.0) -> None:
        """Deliver what is queued, then end the thread."""
        self._queue.put(None)
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=timeout_s)
        self._thread = None
        self.flush()

    def flush(self) -> None:
        """Deliver queued events now, when no thread does it."""
        if self._thread is not None:
            return
        while True:
            try:
                event = self._queue.get_nowait()
            except queue.Empty:
                return
            if event is not None:
                self._deliver(event)

    def _loop(self) -> None:
        while True:
            event = self._queue.get()  # blocks: no polling
            if event is None:
                return
            self._deliver(event)

    def _deliver(self, event: GloveEvent) -> None:
        try:
            for callback in list(self._listeners):
                try:
                    callback(event)
                except Exception:  # a broken listener must not stop the glove's safety loop
                    log.exception("glove event listener failed on %s", type(event).__name__)
        finally:
            with self._done:
                self._delivered += 1
                self._done.notify_all()
