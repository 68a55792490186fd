"""Exit codes and the app's exceptions; every command ends through one of these codes."""

from __future__ import annotations

import enum

from drivers.errors import DriverError, HardwareFault, MissingDriverDependency
from drivers.glove.errors import StimulationStopped
from profiles.errors import ProfileError, ProfileNotFound
from vision.errors import BadImage, MissingOcrEngine, VisionError


class ExitCode(enum.IntEnum):
    """Process exit codes shared by every `fingereye` subcommand."""

    OK = 0
    FAILURE = 1
    USAGE = 2
    MISSING_DEPENDENCY = 3
    HARDWARE_FAULT = 4
    BAD_INPUT = 5
    SAFETY_STOP = 6
    # A server the command needs (the study's PostgreSQL) cannot be reached; nothing was lost
    # and the same command can simply be run again later.
    UNREACHABLE = 7
    INTERRUPTED = 130


class FingerEyeError(Exception):
    """Root of the app's errors; carries the exit code and a one-line message for the user."""

    exit_code: ExitCode = ExitCode.FAILURE

    def __init__(self, message: str, exit_code: ExitCode | None = None) -> None:
        super().__init__(message)
        if exit_code is not None:
            self.exit_code = exit_code


class UsageError(FingerEyeError):
    exit_code = ExitCode.USAGE


class BadInput(FingerEyeError):
    exit_code = ExitCode.BAD_INPUT


class MissingDependency(FingerEyeError):
    exit_code = ExitCode.MISSING_DEPENDENCY


class HardwareError(FingerEyeError):
    exit_code = ExitCode.HARDWARE_FAULT


def exit_code_for(exc: BaseException) -> ExitCode:
    """Map an exception from any layer to the exit code the user sees."""
    if isinstance(exc, FingerEyeError):
        return exc.exit_code
    if isinstance(exc, (BadImage, ProfileNotFound)):
        return ExitCode.BAD_INPUT
    if isinstance(exc, (MissingOcrEngine, MissingDriverDependency)):
        return ExitCode.MISSING_DEPENDENCY
    if isinstance(exc, StimulationStopped):
        return ExitCode.SAFETY_STOP
    if isinstance(exc, HardwareFault):
        return ExitCode.HARDWARE_FAULT
    if isinstance(exc, ProfileError):
        return ExitCode.BAD_INPUT
    if isinstance(exc, (VisionError, DriverError)):
        return ExitCode.FAILURE
    if isinstance(exc, KeyboardInterrupt):
        return ExitCode.INTERRUPTED
    return ExitCode.FAILURE
