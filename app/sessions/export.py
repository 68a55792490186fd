"""Exports for researchers: one CSV (long format) or one JSON document, created with mode 0600.

The CSV has one row per record with a ``record`` column (session, electrode_sample, word, event,
comfort, adverse) and the same columns throughout, so R or pandas read it in one call. The JSON
document nests each session's records under it; electrode samples are column-wise rows.
Both are written to a private temporary file beside the target and renamed into place, so an
interrupted export never leaves half a file under the target's name.
"""

from __future__ import annotations

import contextlib
import csv
import errno
import io
import json
import os
import stat
import time
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from app.sessions.repository import exports, reads
from app.sessions.store import SessionStore, iso

CSV_COLUMNS = (
    "record", "session_id", "user", "device_id", "t_utc", "t_s", "electrode",
    "mean_current_ma", "max_current_ma", "voltage_v", "impedance_kohm", "word", "kind",
    "code", "value", "note",
)  # fmt: skip
SAMPLE_COLUMNS = (
    "t_utc", "t_s", "electrode", "mean_current_ma", "max_current_ma", "voltage_v",
    "impedance_kohm",
)  # fmt: skip
_CHUNK = 20_000


@contextlib.contextmanager
def private_file(path: str | os.PathLike[str]) -> Iterator[IO[str]]:
    """A text file only its owner can read, which appears under ``path`` once complete."""
    target = Path(path)
    tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    os.fchmod(fd, 0o600)  # the umask cannot widen it, an old file cannot keep wider bits
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        _refuse_special(target)  # checked again last: never rename over a device or a link
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


def _refuse_special(target: Path) -> None:
    try:
        mode = os.lstat(target).st_mode
    except FileNotFoundError:
        return
    if not stat.S_ISREG(mode):
        raise IsADirectoryError(errno.EEXIST, "not a regular file: it is not replaced")


def export_csv(
    store: SessionStore,
    out: str | os.PathLike[str],
    user: str | None = None,
    since_unix_s: float | None = None,
) -> dict[str, int]:
    """Write every record of the sessions the store's viewer may see; returns counts."""
    counts = {"sessions": 0, "rows": 0}
    with private_file(out) as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(CSV_COLUMNS)
        for s in store.list_sessions(user, since_unix_s):
            counts["sessions"] += 1
            head = (s.id, s.user, s.device_id)
            w.writerow(
                ("session", *head, iso(s.started_unix_s), 0.0, None, _r(s.mean_current_ma),
                 _r(s.max_current_ma), None, _r(s.mean_impedance_kohm), None, s.mode, s.status,
                 round(s.duration_s, 3), s.end_reason)
            )  # fmt: skip
            for record in exports.CSV_RECORD_KINDS:
                # SQLite writes each line itself (in C): a million rows never become Python
                # tuples, which is what keeps the export of a long study within seconds.
                cur = exports.csv_lines(
                    store.conn, record, _csv_prefix(record, head), s.started_unix_s, s.id
                )
                while rows := cur.fetchmany(_CHUNK):
                    f.write("\n".join([r[0] for r in rows]))
                    f.write("\n")
                    counts["rows"] += len(rows)
    return counts


def _csv_prefix(record: str, head: tuple[object, ...]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="").writerow((record, *head, ""))
    return buf.getvalue()


def export_json(
    store: SessionStore,
    out: str | os.PathLike[str],
    user: str | None = None,
    since_unix_s: float | None = None,
) -> dict[str, int]:
    """Write one JSON document of the sessions the store's viewer may see; returns counts."""
    counts = {"sessions": 0, "rows": 0}
    with private_file(out) as f:
        head = {
            "format": "fingereye-sessions",
            "version": 1,
            "exported_utc": iso(time.time()),
            "filter": {"user": user, "since_unix_s": since_unix_s},
        }
        f.write(json.dumps(head)[:-1] + ', "sessions": [')
        for n, sid in enumerate(store.session_ids(user, since_unix_s)):
            counts["sessions"] += 1
            doc = store.detail(sid)
            f.write(("," if n else "") + json.dumps(doc, ensure_ascii=False)[:-1])
            f.write(', "electrode_samples": {"columns": ' + json.dumps(SAMPLE_COLUMNS))
            f.write(', "rows": [')
            cur = exports.json_sample_rows(store.conn, doc_start(store, sid), sid)
            first = True
            while rows := cur.fetchmany(_CHUNK):
                # SQLite writes each row's JSON (in C); Python only joins them.
                f.write(("" if first else ",") + ",".join([r[0] for r in rows]))
                first = False
                counts["rows"] += len(rows)
            words = [
                {"t_utc": r[0], "word": r[1], "cells": [int(c) for c in r[2].split()]}
                for r in exports.json_words(store.conn, sid)
            ]
            counts["rows"] += len(words)
            f.write(']}, "words": ' + json.dumps(words, ensure_ascii=False) + "}")
        f.write("]}\n")
    return counts


def _r(value: float | None) -> float | None:
    return None if value is None else round(value, 4)


def doc_start(store: SessionStore, session_id: int) -> float:
    return reads.started_unix_s(store.conn, session_id)
