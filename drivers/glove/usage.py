"""Prolonged-use limits as the glove service watches them: per session and per day.

The session is the client's hold on the glove (from its ``hello``); the day adds the reading
time the session log has for the user today. Ahead of a limit ``warn`` is called once per
threshold (the front end speaks it); at the limit ``reached`` is called once (the service ramps
the output down and stops it).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

from drivers.glove.user_limits import UserLimits

log = logging.getLogger(__name__)


class UsageWatch:
    def __init__(
        self,
        limits: UserLimits,
        warn: Callable[[str, float], None],
        reached: Callable[[str], None],
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.limits = limits
        self._warn = warn
        self._reached = reached
        self._clock = clock
        self.started_s = clock()
        self.reached: str | None = None
        self._warned: set[tuple[str, float]] = set()
        self._halt = threading.Event()
        self._thread: threading.Thread | None = None

    def remaining_s(self) -> dict[str, float]:
        elapsed = self._clock() - self.started_s
        out: dict[str, float] = {}
        if self.limits.max_session_s is not None:
            out["session"] = self.limits.max_session_s - elapsed
        if self.limits.daily_total_s is not None:
            out["daily"] = self.limits.daily_total_s - self.limits.used_today_s - elapsed
        return out

    def tick(self) -> None:
        if self.reached is not None:
            return
        remaining = self.remaining_s()
        if not remaining:
            return
        limit, left = min(remaining.items(), key=lambda kv: kv[1])
        if left <= 0:
            self.reached = limit
            self._reached(limit)
            return
        for ahead in sorted(self.limits.warn_before_s):
            if left <= ahead and (limit, ahead) not in self._warned:
                # one warning per threshold; a nearer one supersedes the farther ones
                self._warned.update((limit, a) for a in self.limits.warn_before_s if a >= ahead)
                self._warn(limit, left)
                return

    def start(self, period_s: float = 0.25) -> None:
        def run() -> None:
            while self.reached is None:
                try:
                    self.tick()
                except Exception:  # keep watching: a limit not enforced is worse
                    log.exception("usage watch tick failed")
                if self._halt.wait(period_s):
                    return

        self._thread = threading.Thread(target=run, name="glove-usage", daemon=True)
        self._thread.start()

    def halt(self) -> None:
        self._halt.set()
        t = self._thread
        if t is not None and t is not threading.current_thread():
            t.join(5.0)
