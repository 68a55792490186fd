"""A throw-away PostgreSQL server for the study tests and benchmarks (Debian's `postgresql`).

``initdb`` + ``pg_ctl`` in a temporary folder, listening only on a Unix socket in that folder.
PostgreSQL refuses to run as root, so as root the server runs as the ``postgres`` user Debian's
package creates (or ``nobody``), which owns the folder. Nothing outside the folder is touched.
"""

from __future__ import annotations

import contextlib
import glob
import os
import pwd
import shutil
import socket
import subprocess
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path


def find_bin_dir() -> Path | None:
    """The folder with initdb and pg_ctl, or None when PostgreSQL is not installed."""
    found = shutil.which("initdb")
    if found and shutil.which("pg_ctl"):
        return Path(os.path.realpath(found)).parent
    # Debian keeps them off PATH, under the major version.
    candidates = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"), reverse=True)
    for c in candidates:
        if os.access(Path(c).parent / "pg_ctl", os.X_OK):
            return Path(c).parent
    return None


def _run_as() -> str | None:
    """The user to run the server as (None: this user), when this is root."""
    if os.geteuid() != 0:
        return None
    for name in ("postgres", "nobody"):
        try:
            pwd.getpwnam(name)
        except KeyError:
            continue
        return name
    return None


def _free_port() -> int:
    # Only names the socket file (.s.PGSQL.<port>); a free TCP port keeps it unique per run.
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass
class PgServer:
    bin_dir: Path
    root: Path
    port: int
    user: str | None
    superuser: str = "postgres"

    @property
    def socket_dir(self) -> Path:
        return self.root / "sock"

    @property
    def data_dir(self) -> Path:
        return self.root / "data"

    def dsn(self, dbname: str = "postgres", user: str | None = None) -> str:
        return (
            f"host={self.socket_dir} port={self.port} dbname={dbname} user={user or self.superuser}"
        )

    def _cmd(self, *args: str) -> list[str]:
        if self.user is None:
            return list(args)
        return ["runuser", "-u", self.user, "--", *args]

    def run(self, *args: str, timeout_s: float = 120.0) -> None:
        # In the server's folder: the server's user may not enter the caller's working folder.
        subprocess.run(
            self._cmd(*args), check=True, capture_output=True, text=True, timeout=timeout_s,
            cwd=self.root,
        )  # fmt: skip

    def start(self, fsync: bool = False) -> None:
        self.run(
            str(self.bin_dir / "initdb"), "-D", str(self.data_dir), "-U", self.superuser,
            "--auth=trust", "--encoding=UTF8", "--locale=C.UTF-8", "--no-sync",
        )  # fmt: skip
        opts = (
            f"-c listen_addresses='' -c unix_socket_directories='{self.socket_dir}'"
            f" -p {self.port} -c fsync={'on' if fsync else 'off'} -c max_connections=60"
            " -c shared_buffers=64MB"
        )
        self.run(
            str(self.bin_dir / "pg_ctl"), "-D", str(self.data_dir), "-o", opts, "-w",
            "-t", "60", "-l", str(self.root / "server.log"), "start",
        )  # fmt: skip

    def stop(self) -> None:
        with contextlib.suppress(subprocess.SubprocessError, OSError):
            self.run(str(self.bin_dir / "pg_ctl"), "-D", str(self.data_dir), "-m", "fast",
                     "-w", "stop")  # fmt: skip

    def restart_stopped(self) -> None:
        """Start again after :meth:`stop` (the data folder is kept)."""
        opts = (
            f"-c listen_addresses='' -c unix_socket_directories='{self.socket_dir}'"
            f" -p {self.port} -c fsync=off -c max_connections=60"
        )
        self.run(
            str(self.bin_dir / "pg_ctl"), "-D", str(self.data_dir), "-o", opts, "-w",
            "-t", "60", "-l", str(self.root / "server.log"), "start",
        )  # fmt: skip

    def sql(self, statement: str, dbname: str = "postgres") -> list[tuple[object, ...]]:
        """Run one statement as the superuser; returns its rows (if any)."""
        import psycopg

        with psycopg.connect(self.dsn(dbname), autocommit=True) as conn:
            cur = conn.execute(statement)  # type: ignore[call-overload]
            return list(cur.fetchall()) if cur.description else []

    def create_database(self, name: str) -> str:
        self.sql(f'CREATE DATABASE "{name}"')
        return self.dsn(name)


@contextlib.contextmanager
def throwaway_server(fsync: bool = False) -> Iterator[PgServer]:
    """Start a server in a temporary folder; stop it and remove the folder at the end."""
    bin_dir = find_bin_dir()
    if bin_dir is None:
        raise FileNotFoundError("PostgreSQL (initdb, pg_ctl) is not installed")
    user = _run_as()
    root = Path(tempfile.mkdtemp(prefix="fingereye-pg-"))
    (root / "sock").mkdir()
    if user is not None:
        pw = pwd.getpwnam(user)
        for p in (root, root / "sock"):
            os.chown(p, pw.pw_uid, pw.pw_gid)
    os.chmod(root, 0o755)
    server = PgServer(bin_dir, root, _free_port(), user)
    try:
        server.start(fsync=fsync)
        yield server
    finally:
        server.stop()
        shutil.rmtree(root, ignore_errors=True)
