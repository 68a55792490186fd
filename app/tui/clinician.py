"""The clinician seam: a PIN check, and an in-memory default with a lockout.

The clinician sessions issue supplies the real check (hashed PIN in the database, audit log); it
plugs in by satisfying :class:`PinCheck`.
"""

from __future__ import annotations

import hmac
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable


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
        if not pin.isdigit() or not 4 <= len(pin) <= 12:
            raise ValueError("a clinician PIN is 4 to 12 digits")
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
        return PinResult(
            False, "clinician access is not set up on this device: set FINGEREYE_CLINICIAN_PIN"
        )
