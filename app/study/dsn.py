"""The study server's connection string: from a 0600 file or the environment, never argv.

A command line is visible to every user of the machine (``ps``), so the DSN, which holds a
password, is read from a file only its owner can read (``--to-file``/``--from-file``) or from
``FINGEREYE_STUDY_DSN``. A server reached over the network must use TLS: ``sslmode`` must be
``require``, ``verify-ca`` or ``verify-full`` (verify-full is the one that checks the server's
name; see docs/study.md). A Unix socket or localhost may go without.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from app.study.errors import StudyConfigError

ENV_VAR = "FINGEREYE_STUDY_DSN"
TLS_MODES = ("require", "verify-ca", "verify-full")
_LOCAL_HOSTS = ("", "localhost", "127.0.0.1", "::1")
DEFAULT_CONNECT_TIMEOUT_S = 10


def read_dsn(path: str | os.PathLike[str] | None) -> str:
    """The DSN from ``path`` (which must be 0600 or stricter) or else the environment."""
    if path is None:
        dsn = os.environ.get(ENV_VAR, "").strip()
        if not dsn:
            raise StudyConfigError(
                f"no study server given: use --to-file/--from-file PATH (mode 0600) or {ENV_VAR}"
            )
        return checked(dsn)
    p = Path(path)
    try:
        fd = os.open(p, os.O_RDONLY)
    except OSError as exc:
        raise StudyConfigError(f"cannot read {p}: {exc.strerror or exc}") from exc
    try:
        mode = os.fstat(fd).st_mode
        if mode & (stat.S_IRWXG | stat.S_IRWXO):
            raise StudyConfigError(
                f"{p} is readable by others (mode {stat.S_IMODE(mode):04o}): chmod 600 {p}"
            )
        with os.fdopen(fd, encoding="utf-8") as f:
            fd = -1
            lines = [ln.strip() for ln in f if ln.strip() and not ln.lstrip().startswith("#")]
    finally:
        if fd >= 0:
            os.close(fd)
    if not lines:
        raise StudyConfigError(f"{p} holds no connection string")
    return checked(lines[0])


def checked(dsn: str) -> str:
    """The DSN with a connect timeout; refuses a network server without TLS."""
    from psycopg.conninfo import conninfo_to_dict, make_conninfo

    try:
        params = conninfo_to_dict(dsn)
    except Exception as exc:  # psycopg.ProgrammingError; its message may quote the password
        raise StudyConfigError("the study server's connection string cannot be parsed") from exc
    hosts = str(params.get("host") or params.get("hostaddr") or "").split(",")
    remote = [h for h in hosts if h not in _LOCAL_HOSTS and not h.startswith("/")]
    if remote and str(params.get("sslmode", "")) not in TLS_MODES:
        raise StudyConfigError(
            f"the study server {remote[0]} is reached over the network: add sslmode=verify-full"
            " (or require) to the connection string"
        )
    params.setdefault("connect_timeout", DEFAULT_CONNECT_TIMEOUT_S)
    params.setdefault("application_name", "fingereye")
    return make_conninfo(**params)  # type: ignore[arg-type]


def describe(dsn: str) -> str:
    """Where a DSN points, without its password (for messages)."""
    from psycopg.conninfo import conninfo_to_dict

    p = conninfo_to_dict(dsn)
    host = p.get("host") or p.get("hostaddr") or "local socket"
    return f"{p.get('dbname', '?')} on {host}" + (f":{p['port']}" if p.get("port") else "")
