"""Each user's limits as the glove service enforces them, read from the device's profile store.

The clinician ceiling and comfort maximum come from the user's profile; the prolonged-use limits
from the session log's ``usage_limits`` table (and the profile's ``max_session_minutes``);
without a user, the device's default ceiling applies (``profile_state`` key
``device_ceiling_ma``, which only a clinician sets). Whoever asks, every request is clamped here.
"""

from __future__ import annotations

import dataclasses
import datetime as dt
import json
import logging
import sqlite3
import time
from dataclasses import dataclass
from pathlib import Path

from drivers.glove.errors import GloveError
from drivers.glove.settings import OPAMP_LIMIT_MA, StimulationSettings
from profiles.errors import ProfileNotFound
from profiles.model import Profile
from profiles.store import DEVICE_DEFAULT_CEILING_MA, ProfileStore

log = logging.getLogger(__name__)

DEFAULT_WARN_BEFORE_S = (300.0, 60.0)


class UnknownUser(GloveError):
    """The glove service has no profile for this user: it will not guess their limits."""


@dataclass(frozen=True)
class UserLimits:
    user: str | None
    clinician_ceiling_ma: float
    comfort_max_ma: float
    max_session_s: float | None = None
    daily_total_s: float | None = None
    warn_before_s: tuple[float, ...] = DEFAULT_WARN_BEFORE_S
    used_today_s: float = 0.0


def clamp_settings(
    requested: StimulationSettings, limits: UserLimits, calibration: bool = False
) -> StimulationSettings:
    """The requested settings within the user's ceiling (and comfort maximum, unless a
    calibration, which looks for the comfort maximum below the clinician's ceiling)."""
    ceiling = min(requested.clinician_ceiling_ma, limits.clinician_ceiling_ma, OPAMP_LIMIT_MA)
    top = ceiling if calibration else min(ceiling, limits.comfort_max_ma)
    return dataclasses.replace(
        requested,
        clinician_ceiling_ma=ceiling,
        profile_intensity_ma=min(requested.profile_intensity_ma, top),
    )


class LimitStore:
    """Reads users' limits from the profile database (``None``: device defaults only)."""

    def __init__(self, db_path: str | Path | None) -> None:
        self.db_path = None if db_path is None else Path(db_path)

    def device_ceiling_ma(self) -> float:
        if self.db_path is None or not self.db_path.exists():
            return DEVICE_DEFAULT_CEILING_MA
        with ProfileStore.open(self.db_path) as store:
            return store.device_ceiling_ma()

    def for_user(self, user: str | None) -> UserLimits:
        """The limits for ``user``: their profile's ceiling and comfort maximum, or without a
        profile the device's default ceiling; their prolonged-use limits either way."""
        if user is None or self.db_path is None or not self.db_path.exists():
            ceiling = self.device_ceiling_ma()
            return UserLimits(user, ceiling, ceiling)
        with ProfileStore.open(self.db_path) as store:
            try:
                profile: Profile | None = store.get(user)
            except ProfileNotFound:
                profile = None
            name = user if profile is None else profile.name
            session_s, daily_s, warn = _usage_limits(store.conn, name)
            if profile is None:
                ceiling = comfort = store.device_ceiling_ma()
            else:
                ceiling, comfort = profile.max_intensity_ma, profile.comfort_max_ma
                profile_s = profile.max_session_minutes * 60.0
                session_s = profile_s if session_s is None else min(session_s, profile_s)
            return UserLimits(
                name, ceiling, comfort, session_s, daily_s, warn, _used_today_s(store.conn, name)
            )


def _usage_limits(
    conn: sqlite3.Connection, user: str
) -> tuple[float | None, float | None, tuple[float, ...]]:
    try:
        row = conn.execute(
            "SELECT max_session_s, daily_total_s, warn_before_s FROM usage_limits"
            " WHERE user = ? COLLATE NOCASE",
            (user,),
        ).fetchone()
    except sqlite3.OperationalError:  # no session log on this device yet
        return None, None, DEFAULT_WARN_BEFORE_S
    if row is None:
        return None, None, DEFAULT_WARN_BEFORE_S
    warn = tuple(float(w) for w in json.loads(row[2])) or DEFAULT_WARN_BEFORE_S
    return row[0], row[1], warn


def _used_today_s(conn: sqlite3.Connection, user: str) -> float:
    """Seconds of logged reading sessions since local midnight (as the session log counts)."""
    now = time.time()
    midnight = dt.datetime.fromtimestamp(now).replace(hour=0, minute=0, second=0, microsecond=0)
    start = midnight.timestamp()
    try:
        row = conn.execute(
            "SELECT COALESCE(SUM(MIN(COALESCE(ended_unix_s, last_seen_unix_s), ?)"
            " - MAX(started_unix_s, ?)), 0) FROM sessions WHERE user = ? COLLATE NOCASE"
            " AND COALESCE(ended_unix_s, last_seen_unix_s) > ? AND started_unix_s < ?",
            (now, start, user, start, now),
        ).fetchone()
    except sqlite3.OperationalError:
        return 0.0
    return max(0.0, float(row[0]))
