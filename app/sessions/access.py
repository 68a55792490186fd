"""Clinician access: a PIN kept only as a peppered scrypt hash, rate-limited attempts, an audit
trail.

After ``FREE_ATTEMPTS`` wrong PINs in a row every further attempt is refused for a lockout that
doubles each time (30 s, 60 s, 120 s ... up to an hour). The counter lives in the database and
each attempt is checked and counted in one ``BEGIN IMMEDIATE`` transaction (and, within one
process, under a lock), so attempts made at the same time lock out exactly like attempts made
one after another; restarting the program does not reset it.

The hash is peppered with a device-held key (:func:`app.paths.pin_key_path`, a 0600 file
outside the reader's home), so a copy of the database alone does not allow an offline search.
The first PIN is set once, when the device is installed (``fingereye sessions pin
--pin-stdin``), which also creates the key; after that the PIN changes only with the current
one, and a device whose key exists but whose database lost its PIN refuses a new "first" PIN
(see docs/clinician.md, threat model).
"""

from __future__ import annotations

import hashlib
import hmac
import json
import os
import sqlite3
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from app import paths
from app.sessions.errors import AccessDenied, PinLocked
from app.sessions.repository import clinician as repo
from profiles.db import transaction

SCRYPT_N = 2**14
SCRYPT_R = 8
SCRYPT_P = 1
FREE_ATTEMPTS = 3
LOCKOUT_BASE_S = 30.0
LOCKOUT_MAX_S = 3600.0
MIN_PIN_DIGITS = 6
KEY_BYTES = 32
_LOCK = threading.Lock()  # one attempt at a time in this process (threads may share a conn)


def _hash(pin: str, salt: bytes, n: int, r: int, p: int, pepper: bytes | None = None) -> bytes:
    secret = pin.encode("utf-8")
    if pepper is not None:
        secret = hmac.new(pepper, secret, hashlib.sha256).digest()
    return hashlib.scrypt(secret, salt=salt, n=n, r=r, p=p, maxmem=64 << 20, dklen=32)


def check_pin_format(pin: str) -> None:
    if not pin.isdigit() or len(pin) < MIN_PIN_DIGITS:
        raise AccessDenied(f"a clinician PIN is at least {MIN_PIN_DIGITS} digits")


def key_id(key: bytes) -> str:
    """A short name of the pepper key (not secret: a hash of it)."""
    return hashlib.sha256(b"finger-eye pin key id" + key).hexdigest()[:16]


def read_key(path: Path) -> bytes | None:
    """The device's pepper key, or None when there is none yet."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise AccessDenied(f"cannot read the device's PIN key {path}: {exc.strerror}") from None
    if len(data) != KEY_BYTES:
        raise AccessDenied(f"the device's PIN key {path} is damaged")
    return data


def create_key(path: Path) -> bytes:
    """Create the device's pepper key (0600); refuses to replace an existing one."""
    path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
    key = os.urandom(KEY_BYTES)
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        raise AccessDenied(f"the device's PIN key {path} exists already") from None
    try:
        os.write(fd, key)
        os.fsync(fd)
    finally:
        os.close(fd)
    return key


class ClinicianAccess:
    """The clinician PIN and the audit trail of what clinicians changed."""

    def __init__(
        self,
        conn: sqlite3.Connection,
        clock: Callable[[], float] = time.time,
        key_path: Path | None = None,
    ) -> None:
        self.conn = conn
        self.clock = clock
        self.key_path = key_path if key_path is not None else paths.pin_key_path()

    def has_pin(self) -> bool:
        return repo.has_pin(self.conn)

    def set_pin(self, new_pin: str, current_pin: str | None = None) -> None:
        """Set the first PIN (at installation: creates the device's key), or change it (which
        needs the current one)."""
        check_pin_format(new_pin)
        if self.has_pin():
            if current_pin is None:
                raise AccessDenied("changing the clinician PIN needs the current PIN")
            self.verify(current_pin)
            key = read_key(self.key_path) or create_key(self.key_path)
        else:
            if read_key(self.key_path) is not None:
                # The device was provisioned: a database without a PIN is a lost or replaced one.
                raise AccessDenied(
                    "this device's clinician PIN was set at installation; restore its database"
                    f" (or, as the installer, remove {self.key_path} and set the PIN again)"
                )
            key = create_key(self.key_path)
        self._store(new_pin, key)

    def _store(self, pin: str, key: bytes) -> None:
        salt = os.urandom(16)
        digest = _hash(pin, salt, SCRYPT_N, SCRYPT_R, SCRYPT_P, key)
        with _LOCK, transaction(self.conn):
            repo.store_pin(self.conn, digest, salt, SCRYPT_N, SCRYPT_R, SCRYPT_P, key_id(key))
            self._audit("clinician", "pin_set", None, {})

    def verify(self, pin: str) -> None:
        """Raise unless ``pin`` is the clinician PIN; wrong answers are counted and locked out.

        The check and the count are one transaction: concurrent attempts queue on it.
        """
        upgrade = False
        with _LOCK, transaction(self.conn):
            row = repo.pin_row(self.conn)
            if row is None:
                raise AccessDenied(
                    "no clinician PIN is set yet: the installer sets it with"
                    " `fingereye sessions pin --pin-stdin`"
                )
            stored, salt, n, r, p, failed_before, locked_until_s, pepper_id = row
            now = self.clock()
            if locked_until_s > now:
                raise PinLocked(locked_until_s - now)
            key = None
            if pepper_id is not None:
                key = read_key(self.key_path)
                if key is None or key_id(key) != pepper_id:
                    raise AccessDenied(
                        f"the device's PIN key {self.key_path} is missing or not this database's"
                    )
            ok = hmac.compare_digest(_hash(pin, salt, n, r, p, key), stored)
            locked_until = 0.0
            if ok:
                if failed_before:
                    repo.set_attempts(self.conn, 0, 0)
                upgrade = pepper_id is None  # an older hash: pepper it now
            else:
                failed = int(failed_before) + 1
                if failed >= FREE_ATTEMPTS:
                    lockout = min(LOCKOUT_MAX_S, LOCKOUT_BASE_S * 2 ** (failed - FREE_ATTEMPTS))
                    locked_until = now + lockout
                repo.set_attempts(self.conn, failed, locked_until)
                self._audit("unknown", "pin_rejected", None, {"failed_attempts": failed})
        if not ok:
            if locked_until:
                raise PinLocked(locked_until - now)
            raise AccessDenied("wrong clinician PIN")
        if upgrade:
            try:
                key = read_key(self.key_path) or create_key(self.key_path)
            except AccessDenied:
                return  # the key cannot be made here: the PIN stays as it was
            self._store(pin, key)

    def failed_attempts(self) -> int:
        """Wrong PINs in a row so far (0 without a PIN)."""
        return repo.failed_attempts(self.conn)

    def audit(self, actor: str, action: str, user: str | None, detail: dict[str, Any]) -> None:
        """Record a clinician change in its own transaction."""
        with _LOCK, transaction(self.conn):
            self._audit(actor, action, user, detail)

    def _audit(self, actor: str, action: str, user: str | None, detail: dict[str, Any]) -> None:
        repo.add_audit(
            self.conn, self.clock(), actor, action, user, json.dumps(detail, sort_keys=True)
        )

    def audit_trail(self, user: str | None = None) -> list[dict[str, Any]]:
        return [
            {
                "t_unix_s": r[0],
                "actor": r[1],
                "action": r[2],
                "user": r[3],
                "detail": json.loads(r[4]),
            }
            for r in repo.audit_rows(self.conn, user)
        ]
