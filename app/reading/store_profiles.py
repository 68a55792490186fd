"""The TUI's profiles from the device's profile store (``profiles/store.py``, SQLite).

Adapts :class:`profiles.store.ProfileStore` to :class:`app.reading.profiles.ProfileSource`. A user's
save goes in as a user change (the store refuses any ceiling in it); only the Clinician screen,
after the PIN, saves with ``clinician=True`` and so as the clinician.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Mapping
from typing import Any

from app.errors import BadInput
from app.reading.backend import ReadingMode
from app.reading.profiles import TuiProfile
from profiles.errors import ProfileError
from profiles.model import Profile
from profiles.store import ProfileStore, Role

DEFAULT_NAME = "default"

#: TuiProfile field -> Profile setting, where the names differ.
_RENAMED = {"threshold_ma": "perception_threshold_ma"}
_FIELDS = (
    "output_mode",
    "braille_grade",
    "braille_code",
    "reading_speed_wpm",
    "speech_rate_wpm",
    "speech_volume",
    "speech_voice",
    "intensity_ma",
    "threshold_ma",
    "comfort_max_ma",
    "max_intensity_ma",
    "max_session_minutes",
    "phase_width_us",
    "pulse_rate_hz",
    "electrode_gains",
    "language",
)
CEILING_FIELDS = ("max_intensity_ma", "max_session_minutes")


def to_tui(profile: Profile, overrides: Mapping[str, Any] | None = None) -> TuiProfile:
    values: dict[str, Any] = {f: getattr(profile, _RENAMED.get(f, f)) for f in _FIELDS}
    values["output_mode"] = ReadingMode(profile.output_mode)
    values.update(overrides or {})
    return TuiProfile(profile.name, **values)


class StoreProfiles:
    """Profiles in the device's database; quick calls, safe from any thread."""

    def __init__(
        self, db_path: str | os.PathLike[str], overrides: Mapping[str, Any] | None = None
    ) -> None:
        self._store = ProfileStore.open(db_path)
        self._lock = threading.Lock()
        self._overrides = dict(overrides or {})  # for this run only (the demo's --wpm)

    def names(self) -> list[str]:
        with self._lock:
            names = self._store.names()
        return names or [self.default_name()]

    def get(self, name: str) -> TuiProfile:
        with self._lock:
            try:
                return to_tui(self._store.get(name), self._overrides)
            except ProfileError as exc:
                raise BadInput(str(exc)) from None

    def save(self, profile: TuiProfile, clinician: bool = False) -> None:
        """Store what changed; a ceiling among the changes needs ``clinician``."""
        with self._lock:
            try:
                stored = to_tui(self._store.get(profile.name))
                changes = {
                    _RENAMED.get(f, f): _stored_value(getattr(profile, f))
                    for f in _FIELDS
                    if getattr(profile, f) != getattr(stored, f) and getattr(profile, f) is not None
                }
                if changes:
                    role = Role.CLINICIAN if clinician else Role.USER
                    self._store.update(profile.name, changes, role=role)
            except ProfileError as exc:
                raise BadInput(str(exc)) from None
        self._overrides.clear()  # saved: what is stored is what is used from now on

    def create(self, profile: TuiProfile, clinician: bool = False) -> None:
        """Store a new profile; ceilings other than the defaults need ``clinician``."""
        values = {
            _RENAMED.get(f, f): _stored_value(getattr(profile, f))
            for f in _FIELDS
            if getattr(profile, f) is not None
        }
        role = Role.CLINICIAN if clinician else Role.USER
        with self._lock:
            try:
                self._store.create(Profile(name=profile.name).replace(**values), role=role)
            except ProfileError as exc:
                raise BadInput(str(exc)) from None

    def delete(self, name: str, clinician: bool = False) -> None:
        with self._lock:
            try:
                self._store.delete(name, role=Role.CLINICIAN if clinician else Role.USER)
            except ProfileError as exc:
                raise BadInput(str(exc)) from None

    def default_ceilings(self) -> tuple[float, int]:
        """The ceilings a profile gets when no clinician set any (the model's)."""
        d = Profile(name="new")
        return d.max_intensity_ma, d.max_session_minutes

    def select(self, name: str) -> None:
        """Make ``name`` the device's starting profile."""
        with self._lock:
            try:
                self._store.set_active(name)
            except ProfileError as exc:
                raise BadInput(str(exc)) from None

    def default_name(self) -> str:
        with self._lock:
            active = self._store.active_name()
            if active:
                return active
            names = self._store.names()
            if names:
                return names[0]
            # A device without any profile: one with the model's safe defaults, stored so the
            # clinician can set its ceilings (the first profile becomes the active one).
            self._store.create(self._store.new_profile(DEFAULT_NAME))
            if self._store.active_name() is None:
                self._store.set_active(DEFAULT_NAME)
            return DEFAULT_NAME

    def close(self) -> None:
        with self._lock:
            self._store.close()


def _stored_value(value: Any) -> Any:
    return value.value if isinstance(value, ReadingMode) else value
