"""Exceptions of the session log and the clinician functions."""

from __future__ import annotations

from app.errors import ExitCode, FingerEyeError


class SessionError(FingerEyeError):
    """Root of every session-log and clinician error."""


class SessionNotFound(SessionError):
    """No such session, or not one this viewer may see."""

    exit_code = ExitCode.BAD_INPUT


class AccessDenied(SessionError):
    """A clinician function without the right PIN."""

    exit_code = ExitCode.USAGE


class PinLocked(AccessDenied):
    """Too many wrong PINs: attempts are refused until the lockout ends."""

    def __init__(self, retry_after_s: float) -> None:
        super().__init__(f"too many wrong PINs: try again in {retry_after_s:.0f} s")
        self.retry_after_s = retry_after_s


class InvalidLimit(SessionError):
    """A usage limit that makes no sense (negative, zero, daily shorter than a warning)."""

    exit_code = ExitCode.BAD_INPUT


class CalibrationAborted(SessionError):
    """The participant or clinician stopped a calibration or a test."""
