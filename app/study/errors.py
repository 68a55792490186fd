"""Exceptions of the study server functions (sync, report, schema)."""

from __future__ import annotations

from app.errors import ExitCode, FingerEyeError


class StudyError(FingerEyeError):
    """Root of every study-server error."""


class StudyConfigError(StudyError):
    """No connection string, or one kept where others could read it."""

    exit_code = ExitCode.USAGE


class StudyServerUnreachable(StudyError):
    """The server cannot be reached (network down, server stopped, bad host); try later."""

    exit_code = ExitCode.UNREACHABLE


class StudySchemaError(StudyError):
    """The server's schema is missing, newer than this program, or refuses this role."""

    exit_code = ExitCode.FAILURE
