"""The exports' queries (SQLite): SQLite formats each CSV line and JSON row itself (in C).

:mod:`app.sessions.export` writes the files; a million rows never become Python tuples.
"""

from __future__ import annotations

import sqlite3

UTC_EXPR = "strftime('%Y-%m-%dT%H:%M:%fZ', t_unix_s, 'unixepoch')"


# Per record type: its table and what fills the columns electrode..note ("" = empty).
CSV_RECORDS: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    ("electrode_sample", "electrode_samples",
     ("electrode", "mean_current_ma", "max_current_ma", "voltage_v", "impedance_kohm",
      "", "", "", "", "")),
    ("word", "words", ("", "", "", "", "", "text:word", "", "text:cells", "", "")),
    ("event", "session_events",
     ("num:electrode", "", "", "", "", "", "text:kind", "text:code", "num:value", "text:detail")),
    ("comfort", "comfort_ratings", ("", "", "", "", "", "", "", "text:via", "rating", "")),
    ("adverse", "adverse_events", ("", "", "", "", "", "", "text:kind", "", "", "text:note")),
)  # fmt: skip


def _csv_select(table: str, columns: tuple[str, ...]) -> str:
    parts = []
    for c in columns:
        if not c:
            parts.append("''")
        elif c.startswith("text:"):  # quoted as the csv module would, inner quotes doubled
            parts.append(f"'\"' || replace(COALESCE({c[5:]}, ''), '\"', '\"\"') || '\"'")
        elif c.startswith("num:"):
            parts.append(f"COALESCE({c[4:]}, '')")
        else:
            parts.append(c)
    body = " || ',' || ".join(parts)
    return (
        f"SELECT ? || {UTC_EXPR} || ',' || round(t_unix_s - ?, 3) || ',' || {body}"
        f" FROM {table} WHERE session_id = ? ORDER BY t_unix_s"
    )


CSV_RECORD_KINDS = tuple(r for r, _, _ in CSV_RECORDS)
_BY_KIND = {r: (table, columns) for r, table, columns in CSV_RECORDS}


def _plain(conn: sqlite3.Connection) -> sqlite3.Cursor:
    # Plain tuples: the connection's Row objects are neither JSON-serialisable nor as fast.
    cur = conn.cursor()
    cur.row_factory = None
    return cur


def csv_lines(
    conn: sqlite3.Connection, record: str, prefix: str, started_unix_s: float, session_id: int
) -> sqlite3.Cursor:
    """One CSV line (without its newline) per record of this kind in a session, by time."""
    table, columns = _BY_KIND[record]
    return _plain(conn).execute(_csv_select(table, columns), (prefix, started_unix_s, session_id))


def json_sample_rows(
    conn: sqlite3.Connection, started_unix_s: float, session_id: int
) -> sqlite3.Cursor:
    """One JSON array per electrode sample of a session (columns as SAMPLE_COLUMNS), by time."""
    return _plain(conn).execute(
        f"SELECT json_array({UTC_EXPR}, round(t_unix_s - ?, 3), electrode, mean_current_ma,"
        " max_current_ma, voltage_v, impedance_kohm) FROM electrode_samples"
        " WHERE session_id = ? ORDER BY t_unix_s",
        (started_unix_s, session_id),
    )


def json_words(conn: sqlite3.Connection, session_id: int) -> list[tuple[str, str, str]]:
    """(t_utc, word, cells) of a session's words, by time."""
    return [
        (r[0], r[1], r[2])
        for r in _plain(conn).execute(
            f"SELECT {UTC_EXPR}, word, cells FROM words WHERE session_id = ? ORDER BY t_unix_s",
            (session_id,),
        )
    ]
