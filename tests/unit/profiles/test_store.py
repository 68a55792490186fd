from __future__ import annotations

import sqlite3
import stat
import threading
from pathlib import Path

import pytest

from profiles.db import schema_version
from profiles.errors import CeilingExceeded, InvalidSetting, ProfileExists, ProfileNotFound
from profiles.model import Profile
from profiles.store import MIGRATIONS, ProfileStore, Role


@pytest.fixture
def store(tmp_path: Path) -> ProfileStore:
    return ProfileStore.open(tmp_path / "fe.sqlite3")


def test_profiles_persist_in_a_private_database(tmp_path: Path) -> None:
    path = tmp_path / "fe.sqlite3"
    with ProfileStore.open(path) as s:
        s.create(Profile(name="alice", output_mode="both"))
        s.create(Profile(name="bob", braille_grade=1))
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    with ProfileStore.open(path) as s:
        assert s.names() == ["alice", "bob"]
        assert s.get("ALICE").output_mode == "both"
        assert s.get("bob").braille_grade == 1
        assert schema_version(s.conn, "profiles") == len(MIGRATIONS)


def test_names_are_unique_regardless_of_case(store: ProfileStore) -> None:
    store.create(Profile(name="Alice"))
    with pytest.raises(ProfileExists):
        store.create(Profile(name="alice"))


def test_user_cannot_set_a_ceiling(store: ProfileStore) -> None:
    store.create(Profile(name="alice"))
    with pytest.raises(CeilingExceeded, match="only a clinician may change it"):
        store.update("alice", {"max_intensity_ma": 8.0})
    with pytest.raises(CeilingExceeded, match="only a clinician"):
        store.update("alice", {"max_session_minutes": 10})  # not even lower
    assert store.get("alice").max_intensity_ma == 4.0


def test_user_cannot_go_above_a_ceiling(store: ProfileStore) -> None:
    store.create(Profile(name="alice"))
    with pytest.raises(CeilingExceeded):
        store.update("alice", {"comfort_max_ma": 4.5, "intensity_ma": 4.2})
    assert store.get("alice").intensity_ma == 1.5  # nothing landed


def test_user_cannot_create_a_profile_with_raised_ceilings(store: ProfileStore) -> None:
    with pytest.raises(CeilingExceeded):
        store.create(Profile(name="eve", max_intensity_ma=9.0))
    assert store.names() == []


def test_clinician_changes_ceilings_and_it_is_audited(store: ProfileStore) -> None:
    store.create(Profile(name="alice"))
    store.update("alice", {"max_intensity_ma": 6.0, "comfort_max_ma": 5.0}, role=Role.CLINICIAN)
    store.update("alice", {"intensity_ma": 4.5})
    p = store.get("alice")
    assert (p.max_intensity_ma, p.comfort_max_ma, p.intensity_ma) == (6.0, 5.0, 4.5)
    changes = [(c.setting, c.old_value, c.new_value, c.role) for c in store.history("alice")]
    assert ("max_intensity_ma", 4.0, 6.0, "clinician") in changes
    assert ("intensity_ma", 1.5, 4.5, "user") in changes


def test_a_failed_change_leaves_the_profile_untouched(store: ProfileStore) -> None:
    store.create(Profile(name="alice"))
    with pytest.raises(InvalidSetting):
        store.update("alice", {"speech_rate_wpm": 200, "speech_volume": 7})
    assert store.get("alice").speech_rate_wpm == 175
    assert [c.action for c in store.history("alice")] == ["create"]


def test_delete_keeps_the_history(store: ProfileStore) -> None:
    store.create(Profile(name="alice"))
    store.set_active("alice")
    store.delete("alice")
    with pytest.raises(ProfileNotFound, match="no profile named 'alice'"):
        store.get("alice")
    assert store.active_name() is None
    assert [c.action for c in store.history("alice")] == ["create", "delete"]


def test_put_keeps_stored_ceilings_for_users(store: ProfileStore) -> None:
    store.create(Profile(name="alice"))
    store.update("alice", {"max_intensity_ma": 6.0}, role=Role.CLINICIAN)
    with pytest.raises(CeilingExceeded):
        store.put(Profile(name="alice", max_intensity_ma=8.0))
    stored = store.put(Profile(name="ALICE", max_intensity_ma=6.0, output_mode="audio"))
    assert stored.name == "alice" and store.get("alice").output_mode == "audio"


def test_concurrent_updates_from_two_connections_all_land(tmp_path: Path) -> None:
    path = tmp_path / "fe.sqlite3"
    with ProfileStore.open(path) as s:
        s.create(Profile(name="alice"))
    errors: list[BaseException] = []

    def bump(setting: str, values: list[int]) -> None:
        try:
            with ProfileStore.open(path) as s:
                for v in values:
                    s.update("alice", {setting: v})
        except BaseException as exc:  # surfaced below
            errors.append(exc)

    a = threading.Thread(target=bump, args=("reading_speed_wpm", list(range(50, 80))))
    b = threading.Thread(target=bump, args=("speech_rate_wpm", list(range(150, 180))))
    a.start(), b.start()
    a.join(), b.join()
    assert not errors
    with ProfileStore.open(path) as s:
        p = s.get("alice")
        assert (p.reading_speed_wpm, p.speech_rate_wpm) == (79, 179)
        assert len([c for c in s.history("alice") if c.action == "set"]) == 60


def test_a_database_from_a_newer_program_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "fe.sqlite3"
    ProfileStore.open(path).close()
    conn = sqlite3.connect(path)
    conn.execute("UPDATE schema_version SET version = 99 WHERE component = 'profiles'")
    conn.commit()
    conn.close()
    with pytest.raises(RuntimeError, match="newer than this program knows"):
        ProfileStore.open(path)
