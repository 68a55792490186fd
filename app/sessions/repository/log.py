"""The session log's writes: one batch of records in one SQLite transaction.

The only SQL the writer (:mod:`app.sessions.writer`) runs; it keeps the queue, the timing and
the crash safety, this module knows the tables.
"""

from __future__ import annotations

import json
import logging
import sqlite3
import time

from app.sessions import events as ev

log = logging.getLogger("app.sessions.writer")

# (token, record): the writer's handle of a session and one of its records.
Item = tuple[int, "ev.Record | ev.SessionStart"]


def write_batch(
    conn: sqlite3.Connection,
    batch: list[Item],
    ids: dict[int, int],
    live_ids: list[int],
) -> dict[int, int]:
    """Write a batch in one transaction; returns the ids of the sessions it created."""
    new_ids: dict[int, int] = {}
    samples: list[tuple[object, ...]] = []
    words: list[tuple[object, ...]] = []
    events: list[tuple[object, ...]] = []
    comfort: list[tuple[object, ...]] = []
    adverse: list[tuple[object, ...]] = []
    ends: list[tuple[object, ...]] = []
    last_seen: dict[int, float] = {}
    conn.execute("BEGIN IMMEDIATE")
    try:
        for token, rec in batch:
            if isinstance(rec, ev.SessionStart):
                cur = conn.execute(
                    "INSERT INTO sessions (user, device_id, mode, profile_json, started_unix_s,"
                    " last_seen_unix_s) VALUES (?, ?, ?, ?, ?, ?)",
                    (
                        rec.user,
                        rec.device_id,
                        rec.mode,
                        json.dumps(rec.profile, sort_keys=True, default=str),
                        rec.t_unix_s,
                        rec.t_unix_s,
                    ),
                )
                assert cur.lastrowid is not None
                new_ids[token] = cur.lastrowid
                continue
            sid = new_ids.get(token) or ids.get(token)
            if sid is None:  # its start never reached the log (cannot happen: starts are kept)
                log.error("record for an unknown session dropped: %r", rec)
                continue
            t = float(rec.t_unix_s)
            last_seen[sid] = max(t, last_seen.get(sid, t))
            if isinstance(rec, ev.ElectrodeSummary):
                # float()/int(): drivers may hand in numpy scalars, which SQLite cannot bind.
                samples.append(
                    (
                        sid,
                        float(t),
                        int(rec.electrode),
                        float(rec.mean_current_ma),
                        float(rec.max_current_ma),
                        float(rec.voltage_v),
                        float(rec.impedance_kohm),
                    )
                )
            elif isinstance(rec, ev.WordPresented):
                words.append((sid, t, str(rec.word), " ".join(str(int(c)) for c in rec.cells)))
            elif isinstance(rec, ev.ComfortRating):
                comfort.append((sid, t, rec.rating, rec.via))
            elif isinstance(rec, ev.AdverseEvent):
                adverse.append((sid, t, rec.kind, rec.note))
            elif isinstance(rec, ev.SessionEnd):
                ends.append((t, rec.reason, t, sid))
            else:
                events.append((sid, t, *_event_row(rec)))
        if samples:
            conn.executemany("INSERT INTO electrode_samples VALUES (?, ?, ?, ?, ?, ?, ?)", samples)
        if words:
            conn.executemany("INSERT INTO words VALUES (?, ?, ?, ?)", words)
        if events:
            conn.executemany("INSERT INTO session_events VALUES (?, ?, ?, ?, ?, ?, ?)", events)
        if comfort:
            conn.executemany("INSERT INTO comfort_ratings VALUES (?, ?, ?, ?)", comfort)
        if adverse:
            conn.executemany("INSERT INTO adverse_events VALUES (?, ?, ?, ?)", adverse)
        # A live session is "seen" now even without records (paused, audio only), so the daily
        # total after a crash still counts the time it was running.
        now = time.time()
        for sid in set(live_ids) | set(new_ids.values()):
            last_seen[sid] = max(now, last_seen.get(sid, now))
        conn.executemany(
            "UPDATE sessions SET last_seen_unix_s = MAX(last_seen_unix_s, ?) WHERE id = ?",
            [(t, sid) for sid, t in last_seen.items()],
        )
        if ends:
            conn.executemany(
                "UPDATE sessions SET ended_unix_s = ?, end_reason = ?,"
                " last_seen_unix_s = MAX(last_seen_unix_s, ?) WHERE id = ?",
                ends,
            )
        conn.execute("COMMIT")
    except BaseException:
        if conn.in_transaction:
            conn.execute("ROLLBACK")
        raise
    return new_ids


def _event_row(rec: ev.Record) -> tuple[str, str, str, float | None, int | None]:
    """(kind, code, detail, value, electrode) of a session event."""
    if isinstance(rec, ev.Pause):
        return ("pause" if rec.paused else "resume", rec.reason, "", None, None)
    if isinstance(rec, ev.ModeChanged):
        return ("mode", rec.mode, "", None, None)
    if isinstance(rec, ev.IntensityChanged):
        return ("intensity", "", "", float(rec.intensity_ma), _opt_int(rec.electrode))
    if isinstance(rec, ev.Fault):
        return ("fault", str(rec.code), str(rec.message), None, _opt_int(rec.electrode))
    if isinstance(rec, ev.EmergencyStop):
        return ("emergency_stop", rec.source, "", None, None)
    if isinstance(rec, ev.LimitNotice):
        kind = "limit_reached" if rec.reached else "limit_warning"
        return (kind, rec.limit, "", float(rec.remaining_s), None)
    raise TypeError(f"the session log does not take {type(rec).__name__}")


def _opt_int(value: object) -> int | None:
    return None if value is None else int(value)  # type: ignore[call-overload]
