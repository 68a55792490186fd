"""The study server: connecting, and its schema created and migrated by versioned SQL files.

The files are ``app/study/sql/NNN_name.sql``; each runs once, in order, in its own transaction,
recorded in ``study_schema_migrations``. Only the study's owner role runs them
(``fingereye study init``); devices and clinicians only check the version.
"""

from __future__ import annotations

import re
from importlib import resources
from typing import Any

from app.study.dsn import describe
from app.study.errors import StudySchemaError, StudyServerUnreachable

_NAME = re.compile(r"^(\d{3})_[a-z0-9_]+\.sql$")


def migrations() -> list[tuple[int, str, str]]:
    """(version, file name, SQL) of every schema file in the package, oldest first."""
    out = []
    for f in resources.files("app.study").joinpath("sql").iterdir():
        m = _NAME.match(f.name)
        if m:
            out.append((int(m.group(1)), f.name, f.read_text(encoding="utf-8")))
    out.sort()
    for n, (version, name, _) in enumerate(out, start=1):
        if version != n:
            raise StudySchemaError(f"schema file {name} is out of sequence (expected {n:03d})")
    return out


LATEST_VERSION = len(migrations())


def connect(dsn: str, then: str = "try again later") -> Any:
    """A psycopg connection; a server that cannot be reached is one clear error.

    Args:
        dsn: the connection string (:func:`app.study.dsn.read_dsn`).
        then: what the user can do about it, the end of the error's line.
    """
    import psycopg

    try:
        return psycopg.connect(dsn)
    except psycopg.OperationalError as exc:
        raise StudyServerUnreachable(
            f"cannot reach the study server ({describe(dsn)}): {_first_line(exc)}; {then}"
        ) from exc


def _first_line(exc: BaseException) -> str:
    """The server's own one-line message (no SQL excerpt, no caret line)."""
    diag = getattr(exc, "diag", None)
    primary = getattr(diag, "message_primary", None) if diag is not None else None
    if primary:
        return str(primary)
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    text = lines[0] if lines else type(exc).__name__
    return text.removeprefix("FATAL:").strip()


def schema_version(conn: Any) -> int:
    """The server's schema version (0 for an empty database)."""
    row = conn.execute("SELECT to_regclass('study_schema_migrations') IS NOT NULL").fetchone()
    if not row[0]:
        return 0
    row = conn.execute("SELECT COALESCE(MAX(version), 0) FROM study_schema_migrations").fetchone()
    return int(row[0])


def check_schema(conn: Any) -> str:
    """The study's id, once the schema is one this program knows; else StudySchemaError."""
    import psycopg

    try:
        version = schema_version(conn)
        if version == 0:
            raise StudySchemaError(
                "the study server has no Finger-Eye schema yet: run `fingereye study init`"
            )
        if version > LATEST_VERSION:
            raise StudySchemaError(
                f"the study server's schema is version {version}, newer than this program"
                f" ({LATEST_VERSION}): update Finger-Eye"
            )
        if version < LATEST_VERSION:
            raise StudySchemaError(
                f"the study server's schema is version {version}; this program needs"
                f" {LATEST_VERSION}: run `fingereye study init` to migrate it"
            )
        row = conn.execute("SELECT study_uid FROM study_info WHERE id = 1").fetchone()
    except psycopg.errors.InsufficientPrivilege as exc:
        raise StudySchemaError(f"the study server refused this role: {_first_line(exc)}") from exc
    conn.rollback()
    return str(row[0])


def migrate(conn: Any) -> tuple[int, int]:
    """Apply the schema files the server has not run yet; returns (version before, after)."""
    import psycopg

    try:
        with conn.transaction():
            conn.execute(
                "CREATE TABLE IF NOT EXISTS study_schema_migrations ("
                " version integer PRIMARY KEY, name text NOT NULL,"
                " applied_at timestamptz NOT NULL DEFAULT now())"
            )
        before = schema_version(conn)
        if before > LATEST_VERSION:
            raise StudySchemaError(
                f"the study server's schema is version {before}, newer than this program"
            )
        for version, name, sql in migrations()[before:]:
            with conn.transaction():
                # Two `study init` at once: the second waits here, then finds the file applied.
                conn.execute("LOCK TABLE study_schema_migrations IN EXCLUSIVE MODE")
                if schema_version(conn) >= version:
                    continue
                conn.execute(sql)
                conn.execute(
                    "INSERT INTO study_schema_migrations (version, name) VALUES (%s, %s)",
                    (version, name),
                )
    except psycopg.errors.InsufficientPrivilege as exc:
        raise StudySchemaError(
            f"this role may not change the study schema: {_first_line(exc)}"
        ) from exc
    return before, schema_version(conn)
