"""Per-session charts for the Clinician screen: what to plot, and a one-line summary of each.

The charts are for the eye; the summaries carry the same news for the ear and a braille display
("intensity: 5 sessions, from 1.5 to 2.5 milliamps, rising"). The series come from
``SessionStore.user_series`` (app/sessions/store.py), the same as the HTML report's plots.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

# (series key, chart title, unit on the axis, unit said aloud, plotted as bars)
CHARTS: tuple[tuple[str, str, str, str, bool], ...] = (
    ("mean_current_ma", "intensity", "mA", "milliamps", False),
    ("mean_impedance_kohm", "impedance", "kΩ", "kilohms", False),
    ("comfort_mean", "comfort", "1-5", "out of 5", False),
    ("reading_speed_wpm", "reading speed", "wpm", "words per minute", False),
    ("faults", "faults", "faults", "faults", True),
)
STEADY_FRACTION = 0.05  # a change smaller than this share of the values' size is "steady"


@dataclass(frozen=True)
class Chart:
    key: str
    title: str
    unit: str
    sessions: tuple[int, ...]  # the x axis: session numbers 1..n of this user (oldest first)
    values: tuple[float, ...]  # only the sessions that have this data
    total_sessions: int
    bars: bool
    summary: str


def _number(value: float) -> str:
    return f"{value:.3g}" if abs(value) < 1000 else f"{value:.0f}"


def _trend(first: float, last: float, values: Sequence[float]) -> str:
    scale = max(abs(v) for v in values) or 1.0
    if abs(last - first) <= STEADY_FRACTION * scale:
        return "steady"
    return "rising" if last > first else "falling"


def summarise(
    title: str, spoken_unit: str, values: Sequence[float], total: int, counts: bool
) -> str:
    """One line a listener can take in: how many sessions, where it started and ended, the trend."""
    if total == 0:
        return f"{title}: no sessions yet"
    if not values:
        return f"{title}: no data in {_plural(total, 'session')}"
    of = f"{len(values)} of {total} sessions" if len(values) < total else _plural(total, "session")
    if counts:
        worst = max(values)
        in_all = sum(values)
        if in_all == 0:
            return f"{title}: {of}, none"
        return (
            f"{title}: {of}, {_number(in_all)} in all, at most {_number(worst)} in one session,"
            f" {_number(values[-1])} in the last"
        )
    if len(values) == 1:
        return f"{title}: {of}, {_number(values[0])} {spoken_unit}"
    first, last = values[0], values[-1]
    return (
        f"{title}: {of}, from {_number(first)} to {_number(last)} {spoken_unit},"
        f" {_trend(first, last, values)}"
    )


def _plural(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")


def charts_for(series: Mapping[str, Sequence[Any]]) -> list[Chart]:
    """The Clinician screen's charts from ``user_series``; sessions without the data are skipped."""
    total = len(series.get("session_id", ()))
    out = []
    for key, title, unit, spoken_unit, bars in CHARTS:
        points = [
            (i + 1, float(v))
            for i, v in enumerate(series.get(key, [None] * total))
            if v is not None
        ]
        values = tuple(v for _, v in points)
        out.append(
            Chart(
                key,
                title,
                unit,
                tuple(i for i, _ in points),
                values,
                total,
                bars,
                summarise(title, spoken_unit, values, total, counts=bars),
            )
        )
    return out
