"""The clinician seam: a PIN check, and an in-memory default with a lockout.

:class:`StoredPin` is the real check (the session log's scrypt PIN, its lockout and audit trail)
and, behind it, the session log's per-session series for the Clinician screen's charts and the
place a guided calibration is kept; the in-memory ones are for tests.
"""

from __future__ import annotations

import hmac
import os
import sqlite3
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

from app.sessions.access import FREE_ATTEMPTS, MIN_PIN_DIGITS, ClinicianAccess
from app.sessions.calibration import CalibrationResult, store_calibration
from app.sessions.errors import AccessDenied, PinLocked
from app.sessions.schema import open_database
from app.sessions.store import SessionStore, Viewer


@dataclass(frozen=True)
class PinResult:
    ok: bool
    message: str  # what to tell the user, e.g. "wrong PIN, 2 tries left"


@runtime_checkable
class PinCheck(Protocol):
    def verify(self, pin: str) -> PinResult: ...


class InMemoryPin:
    """Compares against one PIN; after ``max_attempts`` wrong tries it refuses for a while."""

    def __init__(
        self,
        pin: str,
        max_attempts: int = 3,
        lockout_s: float = 60.0,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if not pin.isdigit() or not MIN_PIN_DIGITS <= len(pin) <= 12:
            raise ValueError(f"a clinician PIN is {MIN_PIN_DIGITS} to 12 digits")
        self._pin = pin
        self._max = max_attempts
        self._lockout_s = lockout_s
        self._clock = clock
        self._failures = 0
        self._locked_until = 0.0

    def verify(self, pin: str) -> PinResult:
        now = self._clock()
        if now < self._locked_until:
            wait_s = int(self._locked_until - now) + 1
            return PinResult(False, f"locked, try again in {wait_s} seconds")
        if hmac.compare_digest(pin.strip().encode(), self._pin.encode()):
            self._failures = 0
            return PinResult(True, "clinician access granted")
        self._failures += 1
        if self._failures >= self._max:
            self._failures = 0
            self._locked_until = now + self._lockout_s
            return PinResult(False, f"wrong PIN, locked for {int(self._lockout_s)} seconds")
        left = self._max - self._failures
        return PinResult(False, f"wrong PIN, {left} {'try' if left == 1 else 'tries'} left")


class NoClinicianPin:
    """Where no PIN has been set up: clinician access is refused, never opened by default."""

    def verify(self, pin: str) -> PinResult:
        return PinResult(False, "clinician access is not set up here: no PIN was given")


NO_PIN_MESSAGE = (
    "no clinician PIN is set on this device. A clinician sets one on the command line with: "
    "fingereye sessions pin"
)


class StoredPin:
    """The clinician PIN of the session log (scrypt hash, lockout and audit in the database).

    Each check opens the database briefly, so a PIN set or changed with `fingereye sessions pin`
    while the app runs counts at once, and the lockout survives a restart.
    """

    def __init__(self, db_path: str | os.PathLike[str]) -> None:
        self._db_path = db_path

    def _access(self) -> tuple[sqlite3.Connection, ClinicianAccess]:
        conn = open_database(self._db_path)
        return conn, ClinicianAccess(conn)

    def setup_message(self) -> str | None:
        """What to tell a user before they type anything: how a PIN is set, when none is."""
        conn, access = self._access()
        try:
            return None if access.has_pin() else NO_PIN_MESSAGE
        finally:
            conn.close()

    def session_series(self, user: str) -> dict[str, list[Any]]:
        """One user's per-session series (``SessionStore.user_series``), for the charts.

        Only the Clinician screen calls this, and only after the PIN was accepted.
        """
        conn = open_database(self._db_path)
        try:
            return SessionStore(conn, Viewer.clinician()).user_series(user)
        finally:
            conn.close()

    def store_calibration(self, user: str, result: CalibrationResult) -> int:
        """Keep a guided calibration (every trial) with its audit entry; returns its id.

        Only called after the PIN was accepted (the TUI's calibration screen is behind it).
        """
        conn, access = self._access()
        try:
            return store_calibration(conn, user, result, access)
        finally:
            conn.close()

    def verify(self, pin: str) -> PinResult:
        conn, access = self._access()
        try:
            if not access.has_pin():
                return PinResult(False, NO_PIN_MESSAGE)
            try:
                access.verify(pin.strip())
            except PinLocked as exc:
                return PinResult(False, f"locked, try again in {_seconds(exc)} seconds")
            except AccessDenied:
                left = max(0, FREE_ATTEMPTS - access.failed_attempts())
                return PinResult(False, f"wrong PIN, {left} {'try' if left == 1 else 'tries'} left")
            return PinResult(True, "clinician access granted")
        finally:
            conn.close()


def _seconds(exc: PinLocked) -> int:
    return int(exc.retry_after_s) + 1
