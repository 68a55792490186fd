"""Clinician access: a PIN kept only as an scrypt hash, rate-limited attempts, an audit trail.

After ``FREE_ATTEMPTS`` wrong PINs in a row every further attempt is refused for a lockout that
doubles each time (30 s, 60 s, 120 s ... up to an hour). The counter lives in the database, so
restarting the program does not reset it.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import os
import sqlite3
import time
from collections.abc import Callable
from typing import Any

from app.sessions.errors import AccessDenied, PinLocked
from app.sessions.repository import clinician as repo
from profiles.db import transaction

SCRYPT_N = 2**14
SCRYPT_R = 8
SCRYPT_P = 1
FREE_ATTEMPTS = 3
LOCKOUT_BASE_S = 30.0
LOCKOUT_MAX_S = 3600.0
MIN_PIN_DIGITS = 4


def _hash(pin: str, salt: bytes, n: int, r: int, p: int) -> bytes:
    return hashlib.scrypt(pin.encode("utf-8"), salt=salt, n=n, r=r, p=p, maxmem=64 << 20, dklen=32)


def check_pin_format(pin: str) -> None:
    if not pin.isdigit() or len(pin) < MIN_PIN_DIGITS:
        raise AccessDenied(f"a clinician PIN is at least {MIN_PIN_DIGITS} digits")


class ClinicianAccess:
    """The clinician PIN and the audit trail of what clinicians changed."""

    def __init__(self, conn: sqlite3.Connection, clock: Callable[[], float] = time.time) -> None:
        self.conn = conn
        self.clock = clock

    def has_pin(self) -> bool:
        return repo.has_pin(self.conn)

    def set_pin(self, new_pin: str, current_pin: str | None = None) -> None:
        """Set the first PIN, or change it (which needs the current one)."""
        check_pin_format(new_pin)
        if self.has_pin():
            if current_pin is None:
                raise AccessDenied("changing the clinician PIN needs the current PIN")
            self.verify(current_pin)
        salt = os.urandom(16)
        digest = _hash(new_pin, salt, SCRYPT_N, SCRYPT_R, SCRYPT_P)
        with transaction(self.conn):
            repo.store_pin(self.conn, digest, salt, SCRYPT_N, SCRYPT_R, SCRYPT_P)
            self._audit("clinician", "pin_set", None, {})

    def verify(self, pin: str) -> None:
        """Raise unless ``pin`` is the clinician PIN; wrong answers are counted and locked out."""
        row = repo.pin_row(self.conn)
        if row is None:
            raise AccessDenied("no clinician PIN is set yet: set one with `fingereye sessions pin`")
        stored, salt, n, r, p, failed_before, locked_until_s = row
        now = self.clock()
        if locked_until_s > now:
            raise PinLocked(locked_until_s - now)
        digest = _hash(pin, salt, n, r, p)
        if hmac.compare_digest(digest, stored):
            if failed_before:
                with transaction(self.conn):
                    repo.set_attempts(self.conn, 0, 0.0)
            return
        failed = int(failed_before) + 1
        locked_until = 0.0
        if failed >= FREE_ATTEMPTS:
            lockout = min(LOCKOUT_MAX_S, LOCKOUT_BASE_S * 2 ** (failed - FREE_ATTEMPTS))
            locked_until = now + lockout
        with transaction(self.conn):
            repo.set_attempts(self.conn, failed, locked_until)
            self._audit("unknown", "pin_rejected", None, {"failed_attempts": failed})
        if locked_until:
            raise PinLocked(locked_until - now)
        raise AccessDenied("wrong clinician PIN")

    def failed_attempts(self) -> int:
        """Wrong PINs in a row so far (0 without a PIN)."""
        return repo.failed_attempts(self.conn)

    def audit(self, actor: str, action: str, user: str | None, detail: dict[str, Any]) -> None:
        """Record a clinician change in its own transaction."""
        with transaction(self.conn):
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
