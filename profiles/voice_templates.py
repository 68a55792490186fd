"""A reader's enrolled voice: the takes of each command, in the profiles' database (mode 0600).

Each take is a matrix of mel-band power (frames x bands, float32; ``app/voice/templates.py``
computes and compares them); no audio is kept. The templates belong to a profile: deleting the
profile deletes them (foreign key, ``ON DELETE CASCADE``), and enrolling again replaces them
all in one transaction, so a reader never has half an old and half a new voice.
"""

from __future__ import annotations

import os
import sqlite3
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from profiles import store
from profiles.db import Migration, connect, migrate, transaction
from profiles.errors import InvalidSetting, ProfileNotFound

COMPONENT = "voice_templates"

MIGRATIONS: list[Migration] = [
    # 1: one row per take of a phrase; the matrix as little-endian float32 bytes
    """
    CREATE TABLE voice_templates (
        id INTEGER PRIMARY KEY,
        profile_name TEXT NOT NULL COLLATE NOCASE
            REFERENCES profiles(name) ON UPDATE CASCADE ON DELETE CASCADE,
        phrase TEXT NOT NULL,
        take INTEGER NOT NULL,
        frames INTEGER NOT NULL,
        bands INTEGER NOT NULL,
        mel BLOB NOT NULL,
        recorded_at REAL NOT NULL,
        UNIQUE (profile_name, phrase, take)
    );
    CREATE INDEX voice_templates_by_profile ON voice_templates(profile_name)
    """,
]

MAX_FRAMES = 500  # 5 s: a take longer than that is not one command
MAX_BANDS = 64


@dataclass(frozen=True)
class StoredTake:
    """One enrolled take of a phrase."""

    phrase: str
    take: int
    mel: np.ndarray  # (frames, bands) float32
    recorded_at: float


class VoiceTemplateStore:
    """The enrolled takes of every profile on this device, over one SQLite connection."""

    def __init__(self, conn: sqlite3.Connection) -> None:
        self.conn = conn
        migrate(conn, store.COMPONENT, store.MIGRATIONS)  # the profiles they belong to
        migrate(conn, COMPONENT, MIGRATIONS)

    @classmethod
    def open(cls, path: str | os.PathLike[str]) -> VoiceTemplateStore:
        return cls(connect(Path(path)))

    def close(self) -> None:
        self.conn.close()

    def __enter__(self) -> VoiceTemplateStore:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def replace(self, profile_name: str, takes: Sequence[tuple[str, np.ndarray]]) -> int:
        """Store ``takes`` (phrase, mel matrix) as the profile's whole voice; returns how many.

        Takes of one phrase are numbered in order. Atomic: the old takes go only if all the new
        ones land.
        """
        rows = []
        counts: dict[str, int] = {}
        now = time.time()
        for phrase, mel in takes:
            matrix = np.asarray(mel, dtype="<f4")
            if matrix.ndim != 2 or not 0 < matrix.shape[0] <= MAX_FRAMES:
                raise InvalidSetting(f"a take of {phrase!r} has {matrix.shape} frames")
            if not 0 < matrix.shape[1] <= MAX_BANDS or not np.isfinite(matrix).all():
                raise InvalidSetting(f"a take of {phrase!r} is not a mel matrix")
            take = counts[phrase] = counts.get(phrase, 0) + 1
            rows.append(
                (profile_name, phrase, take, *matrix.shape, matrix.tobytes(), now)
            )  # fmt: skip
        with transaction(self.conn):
            if self.conn.execute(
                "SELECT 1 FROM profiles WHERE name = ?", (profile_name,)
            ).fetchone() is None:  # fmt: skip
                raise ProfileNotFound(f"no profile named {profile_name!r}")
            self.conn.execute("DELETE FROM voice_templates WHERE profile_name = ?", (profile_name,))
            self.conn.executemany(
                "INSERT INTO voice_templates"
                " (profile_name, phrase, take, frames, bands, mel, recorded_at)"
                " VALUES (?, ?, ?, ?, ?, ?, ?)",
                rows,
            )
        return len(rows)

    def load(self, profile_name: str) -> list[StoredTake]:
        """The profile's takes (none if it never enrolled), by phrase and take."""
        rows = self.conn.execute(
            "SELECT phrase, take, frames, bands, mel, recorded_at FROM voice_templates"
            " WHERE profile_name = ? ORDER BY phrase, take",
            (profile_name,),
        ).fetchall()
        return [
            StoredTake(
                r["phrase"],
                int(r["take"]),
                np.frombuffer(r["mel"], dtype="<f4").reshape(int(r["frames"]), int(r["bands"])),
                float(r["recorded_at"]),
            )
            for r in rows
        ]

    def forget(self, profile_name: str) -> int:
        """Delete the profile's enrolled voice; returns how many takes went."""
        with transaction(self.conn):
            cur = self.conn.execute(
                "DELETE FROM voice_templates WHERE profile_name = ?", (profile_name,)
            )
        return cur.rowcount
