"""Reading the session log: lists, one session in full, and per-session series for charts.

Every query goes through a :class:`Viewer`: a user sees only their own sessions, a clinician (who
has given the PIN) sees everyone's. The TUI's Clinician screen and the HTML report use
:meth:`SessionStore.user_series` and :meth:`SessionStore.electrode_series`.
"""

from __future__ import annotations

import datetime as dt
import json
import sqlite3
import time
from dataclasses import asdict, dataclass
from typing import Any

from app.sessions.errors import SessionNotFound
from app.sessions.repository import reads
from app.sessions.repository.reads import used_today_s

# A session without an end that has not been seen for this long was cut short (crash, power).
LIVE_GRACE_S = 10.0


@dataclass(frozen=True)
class Viewer:
    """Who is looking: one user (``user``) or a clinician (``user is None``)."""

    user: str | None

    @classmethod
    def clinician(cls) -> Viewer:
        return cls(None)

    @classmethod
    def of_user(cls, user: str) -> Viewer:
        return cls(user)

    @property
    def is_clinician(self) -> bool:
        return self.user is None


@dataclass(frozen=True)
class SessionSummary:
    id: int
    user: str
    device_id: str
    mode: str
    started_unix_s: float
    ended_unix_s: float | None
    status: str  # "ended", "live" or "interrupted"
    end_reason: str | None
    duration_s: float
    paused_s: float
    words_presented: int
    reading_speed_wpm: float | None
    faults: int
    emergency_stops: int
    comfort_mean: float | None
    adverse_events: int
    mean_current_ma: float | None
    max_current_ma: float | None
    mean_impedance_kohm: float | None

    def as_json(self) -> dict[str, Any]:
        d = asdict(self)
        d["started"] = iso(self.started_unix_s)
        d["ended"] = iso(self.ended_unix_s) if self.ended_unix_s is not None else None
        for k in ("duration_s", "paused_s"):
            d[k] = round(d[k], 1)
        for k in ("reading_speed_wpm", "comfort_mean", "mean_current_ma", "max_current_ma"):
            d[k] = None if d[k] is None else round(d[k], 3)
        if d["mean_impedance_kohm"] is not None:
            d["mean_impedance_kohm"] = round(d["mean_impedance_kohm"], 2)
        return d


def iso(t_unix_s: float) -> str:
    """UTC, ISO 8601 with milliseconds and a Z, as SQLite's strftime writes it in exports."""
    stamp = dt.datetime.fromtimestamp(t_unix_s, dt.UTC).isoformat(timespec="milliseconds")
    return stamp.replace("+00:00", "Z")


def parse_since(text: str) -> float:
    """A date (YYYY-MM-DD, local midnight) or an ISO date-time, as Unix seconds."""
    try:
        when = dt.datetime.fromisoformat(text)
    except ValueError as exc:
        raise ValueError(f"{text!r} is not a date like 2026-12-13") from exc
    if when.tzinfo is None:
        when = when.astimezone()  # naive means local time, as the user typed it
    return when.timestamp()


class SessionStore:
    def __init__(self, conn: sqlite3.Connection, viewer: Viewer) -> None:
        self.conn = conn
        self.viewer = viewer

    def session_ids(self, user: str | None = None, since_unix_s: float | None = None) -> list[int]:
        return reads.session_ids(self.conn, self.viewer.user, user, since_unix_s)

    def users(self) -> list[str]:
        return reads.users(self.conn, self.viewer.user)

    # --- summaries -----------------------------------------------------------------------------

    def list_sessions(
        self, user: str | None = None, since_unix_s: float | None = None
    ) -> list[SessionSummary]:
        return self._summaries(self.session_ids(user, since_unix_s))

    def summary(self, session_id: int) -> SessionSummary:
        if not reads.may_see(self.conn, self.viewer.user, session_id):
            raise SessionNotFound(f"no session {session_id}")
        return self._summaries([session_id])[0]

    def _summaries(self, ids: list[int]) -> list[SessionSummary]:
        if not ids:
            return []
        out: list[SessionSummary] = []
        now = time.time()
        for part in reads.summary_parts(self.conn, ids):
            words, stim, pauses = part["words"], part["stim"], part["pauses"]
            for sid, user, device, mode, started, last_seen, end, reason in part["sessions"]:
                if end is not None:
                    status, stop_t = "ended", float(end)
                elif now - last_seen <= LIVE_GRACE_S:
                    status, stop_t = "live", now
                else:
                    status, stop_t = "interrupted", float(last_seen)
                duration = max(0.0, stop_t - started)
                paused = _paused_s(pauses.get(sid, []), stop_t)
                n_words = int(words.get(sid, 0))
                active = duration - paused
                mean_i, max_i, imp = stim.get(sid, (None, None, None))
                out.append(
                    SessionSummary(
                        id=sid,
                        user=user,
                        device_id=device,
                        mode=mode,
                        started_unix_s=started,
                        ended_unix_s=end,
                        status=status,
                        end_reason=reason,
                        duration_s=duration,
                        paused_s=paused,
                        words_presented=n_words,
                        reading_speed_wpm=n_words * 60.0 / active if active > 1 else None,
                        faults=int(part["faults"].get(sid, 0)),
                        emergency_stops=int(part["stops"].get(sid, 0)),
                        comfort_mean=part["comfort"].get(sid),
                        adverse_events=int(part["adverse"].get(sid, 0)),
                        mean_current_ma=mean_i,
                        max_current_ma=max_i,
                        mean_impedance_kohm=imp,
                    )
                )
        return out

    # --- one session in full ------------------------------------------------------------------

    def detail(self, session_id: int) -> dict[str, Any]:
        """Everything about one session except its per-second samples (see electrode_series)."""
        summary = self.summary(session_id)
        doc = summary.as_json()
        doc["profile"] = json.loads(reads.profile_json(self.conn, session_id))
        doc["events"] = [
            {"t": iso(t), "kind": kind, "code": code, "detail": detail, "value": value,
             "electrode": electrode}
            for t, kind, code, detail, value, electrode in reads.events(self.conn, session_id)
        ]  # fmt: skip
        doc["comfort_ratings"] = [
            {"t": iso(t), "rating": rating, "via": via}
            for t, rating, via in reads.comfort_ratings(self.conn, session_id)
        ]
        doc["adverse_reports"] = [
            {"t": iso(t), "kind": kind, "note": note}
            for t, kind, note in reads.adverse_events(self.conn, session_id)
        ]
        doc["electrodes"] = [
            {
                "electrode": r[0],
                "seconds": r[1],
                "mean_current_ma": round(r[2], 3),
                "max_current_ma": round(r[3], 3),
                "mean_voltage_v": round(r[4], 1),
                "mean_impedance_kohm": round(r[5], 2),
            }
            for r in reads.electrode_totals(self.conn, session_id)
        ]
        doc["recognition_tests"] = [
            {"id": r[0], "kind": r[1], "accuracy": r[2], "mean_response_s": r[3]}
            for r in reads.recognition_tests_of(self.conn, session_id)
        ]
        return doc

    def words(self, session_id: int) -> list[tuple[float, str]]:
        self.summary(session_id)  # raises for sessions this viewer may not see
        return reads.words(self.conn, session_id)

    # --- series for charts (TUI Clinician screen, HTML report) --------------------------------

    def user_series(self, user: str) -> dict[str, list[Any]]:
        """Per-session series for one user, oldest first: what the charts plot.

        Keys: session_id, started_unix_s, duration_min, mean_current_ma, max_current_ma,
        mean_impedance_kohm, comfort_mean, reading_speed_wpm, faults, emergency_stops,
        adverse_events (lists of equal length; None where a session has no such data).
        """
        sessions = self.list_sessions(user=user)
        return {
            "session_id": [s.id for s in sessions],
            "started_unix_s": [s.started_unix_s for s in sessions],
            "duration_min": [s.duration_s / 60.0 for s in sessions],
            "mean_current_ma": [s.mean_current_ma for s in sessions],
            "max_current_ma": [s.max_current_ma for s in sessions],
            "mean_impedance_kohm": [s.mean_impedance_kohm for s in sessions],
            "comfort_mean": [s.comfort_mean for s in sessions],
            "reading_speed_wpm": [s.reading_speed_wpm for s in sessions],
            "faults": [s.faults for s in sessions],
            "emergency_stops": [s.emergency_stops for s in sessions],
            "adverse_events": [s.adverse_events for s in sessions],
        }

    def electrode_series(self, session_id: int) -> dict[int, dict[str, list[float]]]:
        """Within one session, per electrode: t_s (since start), mean_current_ma, impedance_kohm."""
        summary = self.summary(session_id)
        out: dict[int, dict[str, list[float]]] = {}
        for electrode, t, current, impedance in reads.electrode_samples(self.conn, session_id):
            s = out.setdefault(electrode, {"t_s": [], "mean_current_ma": [], "impedance_kohm": []})
            s["t_s"].append(t - summary.started_unix_s)
            s["mean_current_ma"].append(current)
            s["impedance_kohm"].append(impedance)
        return out


__all__ = ["LIVE_GRACE_S", "SessionStore", "SessionSummary", "Viewer", "iso", "parse_since",
           "used_today_s"]  # fmt: skip


def _paused_s(marks: list[tuple[float, str]], stop_t: float) -> float:
    total, since = 0.0, None
    for t, kind in marks:
        if kind == "pause" and since is None:
            since = t
        elif kind == "resume" and since is not None:
            total += t - since
            since = None
    if since is not None:
        total += max(0.0, stop_t - since)
    return total
