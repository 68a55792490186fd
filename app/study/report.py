"""Reports across devices: per participant and per week, from the study server.

A participant is who the clinician enrolled (``fingereye study enrol --user U --participant
CODE`` on each device): every (device, user) enrolled under one code is one participant, so a
participant who reads on two gloves is one row per week, not two. A user nobody enrolled is
reported apart as ``user@device`` (the first 8 characters of the device id), never merged by
name alone: two devices' "alice" need not be one person. Weeks are ISO weeks in UTC, by each
session's start.
"""

from __future__ import annotations

import csv
import datetime as dt
import html
import os
from collections import defaultdict
from dataclasses import asdict, dataclass, field
from typing import Any

from app.sessions.export import private_file
from app.sessions.report import _fmt, _svg

# One row per session on the server with its records aggregated in the server (a device-month
# is a million samples: they never leave PostgreSQL).
SESSION_ROWS_SQL = """
WITH enrol AS (
    SELECT DISTINCT ON (device_uid, user_name) device_uid, user_name, participant_code
    FROM enrolments ORDER BY device_uid, user_name, seq DESC
),
es AS (
    SELECT device_uid, session_seq, count(*) AS n, sum(mean_current_ma) AS sum_mean,
           max(max_current_ma) AS peak, sum(impedance_kohm) AS sum_imp
    FROM electrode_samples GROUP BY device_uid, session_seq
),
w AS (SELECT device_uid, session_seq, count(*) AS n FROM words GROUP BY 1, 2),
c AS (
    SELECT device_uid, session_seq, count(*) AS n, sum(rating) AS total
    FROM comfort_ratings GROUP BY 1, 2
),
ev AS (
    SELECT device_uid, session_seq,
           count(*) FILTER (WHERE kind = 'fault') AS faults,
           count(*) FILTER (WHERE kind = 'emergency_stop') AS stops,
           count(*) FILTER (WHERE kind IN ('limit_warning', 'limit_reached')) AS limits
    FROM session_events GROUP BY 1, 2
),
a AS (SELECT device_uid, session_seq, count(*) AS n FROM adverse_events GROUP BY 1, 2)
SELECT s.device_uid, s.seq, s.user_name, e.participant_code, s.started_unix_s,
       GREATEST(COALESCE(s.ended_unix_s, s.last_seen_unix_s), s.started_unix_s),
       COALESCE(es.n, 0), es.sum_mean, es.peak, es.sum_imp, COALESCE(w.n, 0),
       COALESCE(c.n, 0), c.total, COALESCE(ev.faults, 0), COALESCE(ev.stops, 0),
       COALESCE(ev.limits, 0), COALESCE(a.n, 0)
FROM sessions s
LEFT JOIN enrol e ON e.device_uid = s.device_uid AND e.user_name = s.user_name
LEFT JOIN es ON es.device_uid = s.device_uid AND es.session_seq = s.seq
LEFT JOIN w ON w.device_uid = s.device_uid AND w.session_seq = s.seq
LEFT JOIN c ON c.device_uid = s.device_uid AND c.session_seq = s.seq
LEFT JOIN ev ON ev.device_uid = s.device_uid AND ev.session_seq = s.seq
LEFT JOIN a ON a.device_uid = s.device_uid AND a.session_seq = s.seq
ORDER BY s.started_unix_s, s.device_uid, s.seq
"""

PAUSES_SQL = """
SELECT device_uid, session_seq, t_unix_s, kind FROM session_events
WHERE kind IN ('pause', 'resume') ORDER BY device_uid, session_seq, t_unix_s, seq
"""

CSV_COLUMNS = (
    "participant", "week", "week_start", "devices", "sessions", "session_minutes",
    "mean_current_ma", "max_current_ma", "mean_impedance_kohm", "comfort_mean",
    "comfort_ratings", "words", "reading_speed_wpm", "faults", "emergency_stops",
    "adverse_events", "limit_events",
)  # fmt: skip


@dataclass
class WeekRow:
    """One participant's week."""

    participant: str
    week: str  # ISO week, "2026-W51"
    week_start: str  # its Monday, "2026-12-14"
    devices: list[str] = field(default_factory=list)
    sessions: int = 0
    session_minutes: float = 0.0
    mean_current_ma: float | None = None
    max_current_ma: float | None = None
    mean_impedance_kohm: float | None = None
    comfort_mean: float | None = None
    comfort_ratings: int = 0
    words: int = 0
    reading_speed_wpm: float | None = None
    faults: int = 0
    emergency_stops: int = 0
    adverse_events: int = 0
    limit_events: int = 0
    # Running sums; not reported.
    _samples: int = 0
    _sum_mean: float = 0.0
    _sum_imp: float = 0.0
    _sum_rating: float = 0.0
    _active_min: float = 0.0

    def as_json(self) -> dict[str, Any]:
        d = {k: v for k, v in asdict(self).items() if not k.startswith("_")}
        for k in ("session_minutes", "mean_current_ma", "max_current_ma", "comfort_mean",
                  "reading_speed_wpm", "mean_impedance_kohm"):  # fmt: skip
            if d[k] is not None:
                d[k] = round(d[k], 3)
        return d


def participant_of(device_uid: str, user: str, code: str | None) -> str:
    return code if code else f"{user}@{device_uid[:8]}"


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


def weekly_rows(pg: Any) -> list[WeekRow]:
    """Every participant's weeks, participants in order, weeks oldest first."""
    pauses: dict[tuple[str, int], list[tuple[float, str]]] = defaultdict(list)
    for dev, sid, t, kind in pg.execute(PAUSES_SQL):
        pauses[(dev, sid)].append((t, kind))
    weeks: dict[tuple[str, str], WeekRow] = {}
    for r in pg.execute(SESSION_ROWS_SQL):
        (dev, sid, user, code, start, stop, n, sum_mean, peak, sum_imp, words, n_c, total_c,
         faults, stops, limits, adverse) = r  # fmt: skip
        day = dt.datetime.fromtimestamp(start, dt.UTC).date()
        year, wk, _ = day.isocalendar()
        monday = day - dt.timedelta(days=day.weekday())
        who = participant_of(dev, user, code)
        row = weeks.get((who, f"{year}-W{wk:02d}"))
        if row is None:
            row = weeks[(who, f"{year}-W{wk:02d}")] = WeekRow(
                who, f"{year}-W{wk:02d}", monday.isoformat()
            )
        if dev[:8] not in row.devices:
            row.devices.append(dev[:8])
        duration_min = (stop - start) / 60.0
        row.sessions += 1
        row.session_minutes += duration_min
        row._active_min += max(0.0, duration_min - _paused_s(pauses[(dev, sid)], stop) / 60.0)
        row._samples += n
        row._sum_mean += sum_mean or 0.0
        row._sum_imp += sum_imp or 0.0
        if peak is not None:
            row.max_current_ma = max(peak, row.max_current_ma or 0.0)
        row.words += words
        row.comfort_ratings += n_c
        row._sum_rating += float(total_c or 0)
        row.faults += faults
        row.emergency_stops += stops
        row.limit_events += limits
        row.adverse_events += adverse
    for row in weeks.values():
        if row._samples:
            row.mean_current_ma = row._sum_mean / row._samples
            row.mean_impedance_kohm = row._sum_imp / row._samples
        if row.comfort_ratings:
            row.comfort_mean = row._sum_rating / row.comfort_ratings
        if row._active_min > 1 / 60:
            row.reading_speed_wpm = row.words / row._active_min
    return sorted(weeks.values(), key=lambda w: (w.participant, w.week))


def write_csv(rows: list[WeekRow], out: str | os.PathLike[str]) -> None:
    with private_file(out) as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(CSV_COLUMNS)
        for row in rows:
            d = row.as_json()
            d["devices"] = " ".join(d["devices"])
            w.writerow([d[c] for c in CSV_COLUMNS])


def _participant_section(n: int, who: str, rows: list[WeekRow]) -> str:
    x = list(range(1, len(rows) + 1))
    name = f"p{n}"

    def col(attr: str) -> list[Any]:
        return [getattr(r, attr) for r in rows]

    plots = [
        ("Session minutes", "Minutes of reading sessions per week.",
         _svg(f"{name}-minutes", x, {"minutes": col("session_minutes")}, "minutes", "bar",
              "week")),
        ("Stimulation intensity", "Mean and peak current per week, in mA.",
         _svg(f"{name}-intensity", x, {"mean current": col("mean_current_ma"),
                                       "peak current": col("max_current_ma")}, "mA",
              xlabel="week")),
        ("Electrode impedance", "Mean impedance per week, in kΩ.",
         _svg(f"{name}-impedance", x, {"impedance": col("mean_impedance_kohm")}, "kΩ",
              xlabel="week")),
        ("Comfort", "Mean comfort rating per week, 1 to 5.",
         _svg(f"{name}-comfort", x, {"comfort": col("comfort_mean")}, "rating (1–5)",
              xlabel="week")),
        ("Reading speed", "Words per minute of active reading per week.",
         _svg(f"{name}-wpm", x, {"wpm": col("reading_speed_wpm")}, "words per minute",
              xlabel="week")),
        ("Faults, adverse and limit events", "Faults, adverse events and limit events per week.",
         _svg(f"{name}-events", x, {"faults": col("faults"), "adverse events":
                                    col("adverse_events"), "limit events": col("limit_events")},
              "count", "bar", "week")),
    ]  # fmt: skip
    figures = "\n".join(
        f'<figure><h3>{html.escape(t)}</h3><div role="img" aria-label="{html.escape(alt)}">'
        f"{svg}</div><figcaption>{html.escape(alt)}</figcaption></figure>"
        for t, alt, svg in plots
    )

    def cells(n_week: int, r: WeekRow) -> tuple[object, ...]:
        return (
            n_week, html.escape(r.week), html.escape(" ".join(r.devices)), r.sessions,
            _fmt(r.session_minutes, 1), _fmt(r.mean_current_ma), _fmt(r.max_current_ma),
            _fmt(r.mean_impedance_kohm, 1), _fmt(r.comfort_mean, 1),
            _fmt(r.reading_speed_wpm, 1), r.faults, r.adverse_events, r.limit_events,
        )  # fmt: skip

    body = "\n".join(
        "<tr>" + "".join(f"<td>{c}</td>" for c in cells(n_week, r)) + "</tr>"
        for n_week, r in enumerate(rows, 1)
    )
    return f"""<section><h2>Participant {html.escape(who)}</h2>
{figures}
<table><thead><tr><th>#</th><th>week</th><th>devices</th><th>sessions</th><th>minutes</th>
<th>mean mA</th><th>peak mA</th><th>impedance kΩ</th><th>comfort</th><th>wpm</th>
<th>faults</th><th>adverse events</th><th>limit events</th></tr></thead>
<tbody>
{body}
</tbody></table></section>"""


def render_html(rows: list[WeekRow]) -> str:
    by_who: dict[str, list[WeekRow]] = defaultdict(list)
    for r in rows:
        by_who[r.participant].append(r)
    sections = "\n".join(
        _participant_section(n, who, weeks) for n, (who, weeks) in enumerate(by_who.items(), 1)
    )
    made = dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    sessions = sum(r.sessions for r in rows)
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>Finger-Eye study report</title>
<style>
body {{ font-family: sans-serif; max-width: 60em; margin: 1em auto; padding: 0 1em; }}
table {{ border-collapse: collapse; font-size: 0.9em; }}
td, th {{ border: 1px solid #999; padding: 0.2em 0.5em; text-align: right; }}
figure {{ margin: 1em 0; }} svg {{ max-width: 100%; height: auto; }}
</style></head><body>
<h1>Finger-Eye study report</h1>
<p>{len(by_who)} participants, {sessions} sessions. Weeks are ISO weeks (UTC). Made {made}.</p>
{sections or "<p>No sessions on the study server yet.</p>"}
</body></html>
"""


def write_html(rows: list[WeekRow], out: str | os.PathLike[str]) -> None:
    text = render_html(rows)
    with private_file(out) as f:
        f.write(text)
