"""Time for the driver and the simulator: the real monotonic clock, or a manual one for tests.

The driver never busy-waits: it sleeps on ``threading.Event.wait`` with the real clock, and with a
manual clock a test moves time forward itself.
"""

from __future__ import annotations

import threading
import time
from typing import Protocol


class Clock(Protocol):
    def now(self) -> float:
        """Seconds on a monotonic clock."""
        ...

    def sleep(self, seconds: float) -> None: ...

    @property
    def is_real(self) -> bool: ...


class RealClock:
    is_real = True

    def now(self) -> float:
        return time.monotonic()

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            time.sleep(seconds)


class ManualClock:
    """A clock that moves only when told to (tests, faster-than-real-time runs)."""

    is_real = False

    def __init__(self, start_s: float = 100.0) -> None:
        self._t = float(start_s)
        self._lock = threading.Lock()

    def now(self) -> float:
        with self._lock:
            return self._t

    def advance(self, seconds: float) -> float:
        if seconds < 0:
            raise ValueError("time does not run backwards")
        with self._lock:
            self._t += seconds
            return self._t

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            self.advance(seconds)
