"""Profiles in the shared SQLite database: several users on one device, atomic changes, an audit.

Every change is one transaction that reads, validates and writes, so two programs changing the
same profile never lose each other's change, and a failed change leaves nothing behind. Every
change is also recorded in ``profile_changes`` (who, what, old and new value, when), because a
clinician must be able to see how a user's stimulation settings moved.

Roles: a user may change their own settings but never a clinician ceiling, and never to a value
above one. Only :attr:`Role.CLINICIAN` calls may change ceilings (the app puts the clinician PIN in
front of those).
"""

from __future__ import annotations

import enum
import json
import os
import sqlite3
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from profiles.db import Migration, connect, migrate, transaction
from profiles.errors import (
    CeilingExceeded,
    ClinicianOnly,
    InvalidSetting,
    ProfileExists,
    ProfileNotFound,
)
from profiles.model import CEILINGS, HARDWARE_MAX_MA, SETTINGS, Profile

COMPONENT = "profiles"
# A new profile's clinician ceiling, and the glove's without a profile, until a clinician sets
# the device's own (profile_state key DEVICE_CEILING_KEY).
DEVICE_DEFAULT_CEILING_MA = Profile(name="default").max_intensity_ma
DEVICE_CEILING_KEY = "device_ceiling_ma"

_COLUMNS = ("name", *SETTINGS)

MIGRATIONS: list[Migration] = [
    # 1: one row per profile; gains as a JSON list. Names are unique regardless of case so that
    # "Alice" and "alice" are never two users on one device.
    """
    CREATE TABLE profiles (
        id INTEGER PRIMARY KEY,
        name TEXT NOT NULL UNIQUE COLLATE NOCASE,
        output_mode TEXT NOT NULL,
        braille_grade INTEGER NOT NULL,
        braille_code TEXT NOT NULL,
        reading_speed_wpm INTEGER NOT NULL,
        speech_voice TEXT NOT NULL,
        speech_rate_wpm INTEGER NOT NULL,
        speech_volume REAL NOT NULL,
        intensity_ma REAL NOT NULL,
        phase_width_us INTEGER NOT NULL,
        pulse_rate_hz REAL NOT NULL,
        electrode_gains TEXT NOT NULL,
        perception_threshold_ma REAL NOT NULL,
        comfort_max_ma REAL NOT NULL,
        max_intensity_ma REAL NOT NULL,
        max_session_minutes INTEGER NOT NULL,
        created_at REAL NOT NULL,
        updated_at REAL NOT NULL
    )
    """,
    # 2: the audit of every change, kept when a profile is deleted (never lose a record).
    """
    CREATE TABLE profile_changes (
        id INTEGER PRIMARY KEY,
        profile_name TEXT NOT NULL,
        action TEXT NOT NULL,
        setting TEXT,
        old_value TEXT,
        new_value TEXT,
        role TEXT NOT NULL,
        changed_at REAL NOT NULL
    );
    CREATE INDEX profile_changes_by_name ON profile_changes(profile_name, changed_at)
    """,
    # 3: which profile this device starts with.
    "CREATE TABLE profile_state (key TEXT PRIMARY KEY, value TEXT NOT NULL)",
    # 4: which OCR engine reads this user's pages.
    "ALTER TABLE profiles ADD COLUMN ocr_engine TEXT NOT NULL DEFAULT 'auto'",
    # 5: the reader's language (profiles/languages.py); existing profiles read English.
    "ALTER TABLE profiles ADD COLUMN language TEXT NOT NULL DEFAULT 'en'",
]


class Role(enum.Enum):
    USER = "user"
    CLINICIAN = "clinician"


@dataclass(frozen=True)
class Change:
    """One row of the audit."""

    profile_name: str
    action: str  # create, set, delete, import
    setting: str | None
    old_value: Any
    new_value: Any
    role: str
    changed_at: float


class ProfileStore:
    """The profiles of one device, over one SQLite connection."""

    def __init__(self, conn: sqlite3.Connection) -> None:
        self.conn = conn
        migrate(conn, COMPONENT, MIGRATIONS)

    @classmethod
    def open(cls, path: str | os.PathLike[str]) -> ProfileStore:
        return cls(connect(Path(path)))

    def close(self) -> None:
        self.conn.close()

    def __enter__(self) -> ProfileStore:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    # reading

    def profiles(self) -> list[Profile]:
        rows = self.conn.execute("SELECT * FROM profiles ORDER BY name COLLATE NOCASE").fetchall()
        return [_from_row(r) for r in rows]

    def names(self) -> list[str]:
        rows = self.conn.execute("SELECT name FROM profiles ORDER BY name COLLATE NOCASE")
        return [r[0] for r in rows]

    def get(self, name: str) -> Profile:
        row = self._row(name)
        if row is None:
            raise ProfileNotFound(f"no profile named {name!r}{self._known()}")
        return _from_row(row)

    def exists(self, name: str) -> bool:
        return self._row(name) is not None

    def history(self, name: str | None = None) -> list[Change]:
        sql = "SELECT * FROM profile_changes"
        args: tuple[Any, ...] = ()
        if name is not None:
            sql += " WHERE profile_name = ? COLLATE NOCASE"
            args = (name,)
        rows = self.conn.execute(sql + " ORDER BY id", args).fetchall()
        return [
            Change(
                r["profile_name"],
                r["action"],
                r["setting"],
                _load(r["old_value"]),
                _load(r["new_value"]),
                r["role"],
                r["changed_at"],
            )
            for r in rows
        ]

    # changing

    # the device's clinician defaults

    def device_ceiling_ma(self) -> float:
        """The device's default clinician ceiling: a new profile's, and the glove's without one."""
        row = self.conn.execute(
            "SELECT value FROM profile_state WHERE key = ?", (DEVICE_CEILING_KEY,)
        ).fetchone()
        if row is None:
            return DEVICE_DEFAULT_CEILING_MA
        try:
            value = float(row[0])
        except ValueError:
            return 0.0  # unreadable: nothing flows until a clinician sets it again
        return min(max(value, 0.0), HARDWARE_MAX_MA)

    def set_device_ceiling_ma(self, ceiling_ma: float, role: Role = Role.USER) -> float:
        """Set the device's default ceiling (a clinician's change, audited)."""
        if role is not Role.CLINICIAN:
            raise ClinicianOnly("only a clinician may set the device's default ceiling")
        if not 0.0 <= ceiling_ma <= HARDWARE_MAX_MA:
            raise InvalidSetting(f"device ceiling {ceiling_ma:g} mA is outside 0-10 mA")
        with transaction(self.conn):
            old = self.device_ceiling_ma()
            self.conn.execute(
                "INSERT INTO profile_state(key, value) VALUES (?, ?) "
                "ON CONFLICT(key) DO UPDATE SET value = excluded.value",
                (DEVICE_CEILING_KEY, repr(float(ceiling_ma))),
            )
            self._audit("(device)", "set", DEVICE_CEILING_KEY, old, float(ceiling_ma), role)
        return float(ceiling_ma)

    def new_profile(self, name: str) -> Profile:
        """A new profile at the device's clinician defaults (its ceiling; comfort and intensity
        lowered to fit under it)."""
        ceiling = self.device_ceiling_ma()
        base = Profile(name=name)
        comfort = min(base.comfort_max_ma, ceiling)
        return base.replace(
            max_intensity_ma=ceiling,
            comfort_max_ma=comfort,
            intensity_ma=min(base.intensity_ma, comfort),
            perception_threshold_ma=min(base.perception_threshold_ma, comfort),
        )

    def has_clinician_settings(self, name: str) -> bool:
        """Whether a clinician changed this profile, or its ceilings differ from the device's
        defaults (then deleting it needs the clinician)."""
        profile = self.get(name)
        reference = self.new_profile(profile.name)
        if any(getattr(profile, c) != getattr(reference, c) for c in CEILINGS):
            return True
        row = self.conn.execute(
            "SELECT 1 FROM profile_changes WHERE profile_name = ? COLLATE NOCASE AND role = ?"
            " LIMIT 1",
            (profile.name, Role.CLINICIAN.value),
        ).fetchone()
        return row is not None

    # changing

    def create(self, profile: Profile, role: Role = Role.USER) -> Profile:
        """Store a new profile. A user may not choose ceilings other than the device's."""
        with transaction(self.conn):
            if self._row(profile.name) is not None:
                raise ProfileExists(f"a profile named {profile.name!r} already exists")
            if role is not Role.CLINICIAN:
                _refuse_ceiling_changes(self.new_profile(profile.name), profile)
            self._insert(profile)
            self._audit(profile.name, "create", None, None, profile.as_dict(), role)
        return profile

    def update(self, name: str, changes: Mapping[str, Any], role: Role = Role.USER) -> Profile:
        """Change some settings of one profile atomically; returns the stored profile."""
        with transaction(self.conn):
            old = self.get(name)
            if role is not Role.CLINICIAN:
                touched = sorted(set(changes) & set(CEILINGS))
                if touched:
                    raise CeilingExceeded(
                        f"{touched[0]} is a clinician ceiling; only a clinician may change it"
                    )
            new = old.replace(**changes)
            self._write(old, new, "set", role)
        return new

    def put(self, profile: Profile, role: Role = Role.USER) -> Profile:
        """Create or replace a whole profile (TOML import). Users keep the stored ceilings."""
        with transaction(self.conn):
            row = self._row(profile.name)
            if row is None:
                if role is not Role.CLINICIAN:
                    _refuse_ceiling_changes(self.new_profile(profile.name), profile)
                self._insert(profile)
                self._audit(profile.name, "import", None, None, profile.as_dict(), role)
            else:
                old = _from_row(row)
                if role is not Role.CLINICIAN:
                    _refuse_ceiling_changes(old, profile)
                # keep the stored spelling of the name (names are unique regardless of case)
                profile = profile.replace(name=old.name)
                self._write(old, profile, "import", role)
        return profile

    def delete(self, name: str, role: Role = Role.USER) -> Profile:
        """Delete a profile; one with clinician settings only by a clinician (or deleting and
        creating it again would reset its ceilings)."""
        with transaction(self.conn):
            old = self.get(name)
            if role is not Role.CLINICIAN and self.has_clinician_settings(old.name):
                raise ClinicianOnly(
                    f"profile {old.name} carries clinician settings: deleting it needs the"
                    " clinician PIN"
                )
            self.conn.execute("DELETE FROM profiles WHERE name = ? COLLATE NOCASE", (name,))
            if (self._state("active") or "").lower() == old.name.lower():
                self.conn.execute("DELETE FROM profile_state WHERE key = 'active'")
            self._audit(old.name, "delete", None, old.as_dict(), None, role)
        return old

    # the device's starting profile

    def active_name(self) -> str | None:
        name = self._state("active")
        return name if name and self.exists(name) else None

    def set_active(self, name: str) -> None:
        with transaction(self.conn):
            profile = self.get(name)
            self.conn.execute(
                "INSERT INTO profile_state(key, value) VALUES ('active', ?) "
                "ON CONFLICT(key) DO UPDATE SET value = excluded.value",
                (profile.name,),
            )

    # internals

    def _row(self, name: str) -> sqlite3.Row | None:
        row: sqlite3.Row | None = self.conn.execute(
            "SELECT * FROM profiles WHERE name = ? COLLATE NOCASE", (name,)
        ).fetchone()
        return row

    def _state(self, key: str) -> str | None:
        row = self.conn.execute("SELECT value FROM profile_state WHERE key = ?", (key,)).fetchone()
        return str(row[0]) if row else None

    def _known(self) -> str:
        names = self.names()
        return f" (profiles: {', '.join(names)})" if names else " (no profiles yet)"

    def _insert(self, profile: Profile) -> None:
        values = _to_row(profile)
        now = time.time()
        cols = ", ".join((*_COLUMNS, "created_at", "updated_at"))
        marks = ", ".join("?" for _ in range(len(_COLUMNS) + 2))
        self.conn.execute(f"INSERT INTO profiles ({cols}) VALUES ({marks})", (*values, now, now))

    def _write(self, old: Profile, new: Profile, action: str, role: Role) -> None:
        assignments = ", ".join(f"{c} = ?" for c in _COLUMNS)
        self.conn.execute(
            f"UPDATE profiles SET {assignments}, updated_at = ? WHERE name = ? COLLATE NOCASE",
            (*_to_row(new), time.time(), old.name),
        )
        before, after = old.as_dict(), new.as_dict()
        for key in _COLUMNS:
            if before[key] != after[key]:
                self._audit(new.name, action, key, before[key], after[key], role)

    def _audit(
        self, name: str, action: str, setting: str | None, old: Any, new: Any, role: Role
    ) -> None:
        self.conn.execute(
            "INSERT INTO profile_changes"
            " (profile_name, action, setting, old_value, new_value, role, changed_at)"
            " VALUES (?, ?, ?, ?, ?, ?, ?)",
            (name, action, setting, _dump(old), _dump(new), role.value, time.time()),
        )


def _refuse_ceiling_changes(reference: Profile, proposed: Profile) -> None:
    for ceiling in CEILINGS:
        if getattr(proposed, ceiling) != getattr(reference, ceiling):
            raise CeilingExceeded(
                f"{ceiling} is a clinician ceiling ({getattr(reference, ceiling):g});"
                " only a clinician may change it"
            )


def _to_row(profile: Profile) -> tuple[Any, ...]:
    d = profile.as_dict()
    d["electrode_gains"] = json.dumps(d["electrode_gains"])
    return tuple(d[c] for c in _COLUMNS)


def _from_row(row: sqlite3.Row) -> Profile:
    data = {c: row[c] for c in _COLUMNS}
    data["electrode_gains"] = tuple(json.loads(data["electrode_gains"]))
    return Profile(**data)


def _dump(value: Any) -> str | None:
    return None if value is None else json.dumps(value)


def _load(text: str | None) -> Any:
    return None if text is None else json.loads(text)
