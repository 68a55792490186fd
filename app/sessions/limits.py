"""Prolonged-use limits: maximum session length and daily total per user, set by a clinician.

The program calls :meth:`UsageMonitor.tick` about once a second while a session runs (or starts
the monitor's own thread). Ahead of a limit it speaks a warning; at the limit it announces the
stop, logs it and calls ``on_limit``, which ramps stimulation down and stops it (the default
callback for a :class:`~app.sessions.stimulator.Stimulator` is :func:`ramp_down_and_stop`).
"""

from __future__ import annotations

import json
import logging
import sqlite3
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

from app.sessions import events as ev
from app.sessions.access import ClinicianAccess
from app.sessions.errors import InvalidLimit
from app.sessions.repository import clinician as repo
from app.sessions.stimulator import Stimulator
from app.sessions.store import used_today_s
from drivers.speech.base import SpeechOutput
from profiles.db import transaction

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class UsageLimits:
    max_session_s: float | None = None
    daily_total_s: float | None = None
    warn_before_s: tuple[float, ...] = (300.0, 60.0)

    def __post_init__(self) -> None:
        for name in ("max_session_s", "daily_total_s"):
            v = getattr(self, name)
            if v is not None and v <= 0:
                raise InvalidLimit(f"{name} must be positive")
        if any(w <= 0 for w in self.warn_before_s):
            raise InvalidLimit("warnings must come a positive time ahead of the limit")

    def as_json(self) -> dict[str, object]:
        return {
            "max_session_s": self.max_session_s,
            "daily_total_s": self.daily_total_s,
            "warn_before_s": list(self.warn_before_s),
        }


def load_limits(conn: sqlite3.Connection, user: str) -> UsageLimits | None:
    row = repo.limits_row(conn, user)
    if row is None:
        return None
    return UsageLimits(row[0], row[1], tuple(json.loads(row[2])))


def save_limits(
    conn: sqlite3.Connection,
    user: str,
    limits: UsageLimits,
    access: ClinicianAccess,
    actor: str = "clinician",
) -> None:
    """Store a user's limits (a clinician change: audited with the old and new values)."""
    old = load_limits(conn, user)
    with transaction(conn):
        repo.store_limits(
            conn,
            user,
            limits.max_session_s,
            limits.daily_total_s,
            json.dumps(sorted(limits.warn_before_s, reverse=True)),
            time.time(),
        )
        access._audit(
            actor,
            "limits_set",
            user,
            {"old": old.as_json() if old else None, "new": limits.as_json()},
        )


def ramp_down_and_stop(
    stimulator: Stimulator,
    from_ma: float,
    duration_s: float = 2.0,
    steps: int = 10,
    sleep: Callable[[float], None] = time.sleep,
) -> None:
    """Lower the intensity to zero in even steps, then stop stimulation."""
    try:
        for i in range(steps - 1, -1, -1):
            stimulator.set_intensity_ma(from_ma * i / steps)
            sleep(duration_s / steps)
    finally:
        stimulator.stop()  # whatever happened above, stimulation ends


def _minutes(seconds: float) -> str:
    m = round(seconds / 60)
    if m >= 1:
        return f"{m} minute" + ("s" if m != 1 else "")
    s = round(seconds)
    return f"{s} second" + ("s" if s != 1 else "")


def warning_phrase(limit: str, left_s: float) -> str:
    """What is said ahead of a limit ("session" or "daily")."""
    which = "this session" if limit == "session" else "today"
    return f"Reading time: {_minutes(left_s)} left {which}."


def limit_reached_phrase(limit: str) -> str:
    which = "Session" if limit == "session" else "Daily reading"
    return f"{which} time limit reached. Stimulation is stopping now."


@dataclass
class UsageMonitor:
    """Watches one running session against the user's limits."""

    limits: UsageLimits
    speech: SpeechOutput
    on_limit: Callable[[ev.LimitNotice], None]
    record: Callable[[ev.LimitNotice], object] = lambda _n: None
    used_before_s: float = 0.0  # today's earlier sessions
    clock: Callable[[], float] = time.monotonic
    started_s: float = field(default=-1.0)
    _warned: set[tuple[str, float]] = field(default_factory=set)
    stopped: ev.LimitNotice | None = None
    _thread: threading.Thread | None = None
    _halt: threading.Event = field(default_factory=threading.Event)

    @classmethod
    def for_user(
        cls,
        conn: sqlite3.Connection,
        user: str,
        speech: SpeechOutput,
        on_limit: Callable[[ev.LimitNotice], None],
        record: Callable[[ev.LimitNotice], object] = lambda _n: None,
        clock: Callable[[], float] = time.monotonic,
    ) -> UsageMonitor | None:
        """A monitor with the user's stored limits and today's use so far; None if no limits."""
        limits = load_limits(conn, user)
        if limits is None:
            return None
        return cls(limits, speech, on_limit, record, used_today_s(conn, user), clock)

    def remaining_s(self) -> dict[str, float]:
        if self.started_s < 0:
            self.started_s = self.clock()
        elapsed = self.clock() - self.started_s
        out: dict[str, float] = {}
        if self.limits.max_session_s is not None:
            out["session"] = self.limits.max_session_s - elapsed
        if self.limits.daily_total_s is not None:
            out["daily"] = self.limits.daily_total_s - self.used_before_s - elapsed
        return out

    def may_start(self) -> bool:
        """False when today's total is already used up (say so before stimulating at all)."""
        left = self.remaining_s().get("daily")
        return left is None or left > 0

    def tick(self) -> ev.LimitNotice | None:
        """Check the limits now; returns the notice given, if any."""
        if self.stopped is not None:
            return None
        remaining = self.remaining_s()
        if not remaining:
            return None
        limit, left = min(remaining.items(), key=lambda kv: kv[1])
        if left <= 0:
            notice = ev.LimitNotice(limit, 0.0, reached=True)
            self.stopped = notice
            self.speech.speak(limit_reached_phrase(limit))
            self.record(notice)
            log.info("usage limit %s reached; stopping stimulation", limit)
            self.on_limit(notice)
            return notice
        for ahead in sorted(self.limits.warn_before_s):
            if left <= ahead and (limit, ahead) not in self._warned:
                # One warning per threshold; a later, nearer one supersedes the farther ones.
                self._warned.update((limit, a) for a in self.limits.warn_before_s if a >= ahead)
                notice = ev.LimitNotice(limit, left)
                self.speech.speak(warning_phrase(limit, left))
                self.record(notice)
                return notice
        return None

    def start(self, period_s: float = 1.0) -> None:
        """Tick on a thread of its own until the limit or :meth:`halt`."""
        self.remaining_s()

        def run() -> None:
            while not self._halt.wait(period_s) and self.stopped is None:
                try:
                    self.tick()
                except Exception:  # keep watching: a limit that is not enforced is worse
                    log.exception("usage monitor tick failed")

        self._thread = threading.Thread(target=run, name="usage-monitor", daemon=True)
        self._thread.start()

    def halt(self) -> None:
        self._halt.set()
        if self._thread is not None:
            self._thread.join(5.0)


def warn_list(values: Iterable[float]) -> tuple[float, ...]:
    return tuple(sorted({float(v) for v in values}, reverse=True))
