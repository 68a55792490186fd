"""Exceptions of the profiles package."""

from __future__ import annotations


class ProfileError(Exception):
    """Root of every profile error."""


class ProfileNotFound(ProfileError):
    """No profile of that name."""


class ProfileExists(ProfileError):
    """A profile of that name is already stored."""


class InvalidSetting(ProfileError):
    """A setting outside its validated range or of the wrong kind."""


class CeilingExceeded(InvalidSetting):
    """A user-level change that would raise or pass a clinician's ceiling."""


class ClinicianOnly(ProfileError):
    """A change only a clinician may make (deleting a profile that carries clinician settings,
    the device's default ceiling)."""


class BadProfileFile(ProfileError):
    """A TOML profile file that cannot be read or does not describe a profile."""
