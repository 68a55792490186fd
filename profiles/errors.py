"""Exceptions of the profiles package."""

from __future__ import annotations


class ProfileError(Exception):
    """Root of every profile error."""


class ProfileNotFound(ProfileError):
    """No profile of that name."""


class InvalidSetting(ProfileError):
    """A setting outside its validated range or of the wrong kind."""
