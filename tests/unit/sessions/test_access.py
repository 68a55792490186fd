"""The clinician PIN: scrypt hash only, rate-limited attempts that survive a restart, audit."""

from __future__ import annotations

import hashlib
import sqlite3
import threading
from pathlib import Path

import pytest

from app.sessions.access import ClinicianAccess
from app.sessions.errors import AccessDenied, PinLocked


class Clock:
    def __init__(self) -> None:
        self.t = 1_000_000.0

    def __call__(self) -> float:
        return self.t


def test_the_pin_is_kept_only_as_an_scrypt_hash(conn: sqlite3.Connection) -> None:
    access = ClinicianAccess(conn)
    access.set_pin("482916")
    row = conn.execute("SELECT hash, salt, n, r, p FROM clinician_pin").fetchone()
    assert b"482916" not in bytes(row[0]) and len(row[0]) == 32 and len(row[1]) == 16
    assert (row[2], row[3], row[4]) == (2**14, 8, 1)
    access.verify("482916")
    with pytest.raises(AccessDenied):
        access.verify("000000")


def test_short_or_non_digit_pins_are_refused(conn: sqlite3.Connection) -> None:
    for bad in ("12", "abcd", "", "1234", "12345", "12345a"):
        with pytest.raises(AccessDenied):
            ClinicianAccess(conn).set_pin(bad)
    assert not ClinicianAccess(conn).has_pin()


def test_changing_the_pin_needs_the_current_one(conn: sqlite3.Connection) -> None:
    access = ClinicianAccess(conn)
    access.set_pin("111111")
    with pytest.raises(AccessDenied):
        access.set_pin("222222")
    with pytest.raises(AccessDenied):
        access.set_pin("222222", "999999")
    access.set_pin("222222", "111111")
    access.verify("222222")


def test_wrong_pins_lock_out_for_longer_each_time_even_after_restart(
    conn: sqlite3.Connection,
) -> None:
    clock = Clock()
    access = ClinicianAccess(conn, clock)
    access.set_pin("432198")
    for _ in range(2):
        with pytest.raises(AccessDenied) as info:
            access.verify("000000")
        assert not isinstance(info.value, PinLocked)
    with pytest.raises(PinLocked) as locked:
        access.verify("000000")
    assert locked.value.retry_after_s == pytest.approx(30.0)
    # Even the right PIN is refused during the lockout, and a new program instance knows it.
    restarted = ClinicianAccess(conn, clock)
    with pytest.raises(PinLocked):
        restarted.verify("432198")
    clock.t += 31
    with pytest.raises(PinLocked) as longer:
        restarted.verify("000000")
    assert longer.value.retry_after_s == pytest.approx(60.0)
    clock.t += 61
    restarted.verify("432198")  # the right PIN after the lockout works and resets the count
    with pytest.raises(AccessDenied) as again:
        restarted.verify("000000")
    assert not isinstance(again.value, PinLocked)


def test_changes_leave_an_audit_trail(conn: sqlite3.Connection) -> None:
    access = ClinicianAccess(conn)
    access.set_pin("555555")
    with pytest.raises(AccessDenied):
        access.verify("123456")
    access.audit("clinician", "export", "ana", {"format": "csv"})
    actions = [(a["action"], a["user"]) for a in access.audit_trail()]
    assert actions == [("pin_set", None), ("pin_rejected", None), ("export", "ana")]
    assert [a["detail"] for a in access.audit_trail("ana")] == [{"format": "csv"}]


def test_twenty_concurrent_wrong_pins_lock_out_after_the_third(db_path: Path) -> None:
    # Each attempt on its own connection, as twenty processes or threads would make them.
    from app.sessions.schema import open_database

    setup = open_database(db_path)
    ClinicianAccess(setup).set_pin("482916")
    start = threading.Barrier(20)
    outcomes: list[str] = []

    def attempt() -> None:
        conn = open_database(db_path)
        try:
            start.wait()
            ClinicianAccess(conn).verify("000000")
        except PinLocked:
            outcomes.append("locked")
        except AccessDenied:
            outcomes.append("wrong")
        finally:
            conn.close()

    threads = [threading.Thread(target=attempt) for _ in range(20)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert sorted(outcomes) == ["locked"] * 18 + ["wrong"] * 2  # the third wrong one locks
    failed, locked_until = setup.execute(
        "SELECT failed_attempts, locked_until_unix_s FROM clinician_pin"
    ).fetchone()
    assert failed == 3 and locked_until > 0
    with pytest.raises(PinLocked):
        ClinicianAccess(setup).verify("482916")  # even the right PIN waits out the lockout


def test_twenty_threads_sharing_one_connection_count_every_attempt(
    conn: sqlite3.Connection,
) -> None:
    ClinicianAccess(conn).set_pin("482916")
    outcomes: list[str] = []

    def attempt() -> None:
        try:
            ClinicianAccess(conn).verify("000000")
        except PinLocked:
            outcomes.append("locked")
        except AccessDenied:
            outcomes.append("wrong")

    threads = [threading.Thread(target=attempt) for _ in range(20)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert outcomes.count("wrong") == 2 and outcomes.count("locked") == 18


def test_the_first_pin_is_set_once_per_device(conn: sqlite3.Connection, tmp_path: Path) -> None:
    key = tmp_path / "device" / "pin.key"
    ClinicianAccess(conn, key_path=key).set_pin("482916")
    assert key.stat().st_mode & 0o777 == 0o600 and len(key.read_bytes()) == 32
    # A reader who deletes the PIN row (or the whole database) cannot set a "first" PIN again.
    conn.execute("DELETE FROM clinician_pin")
    with pytest.raises(AccessDenied, match="set at installation"):
        ClinicianAccess(conn, key_path=key).set_pin("111111")
    assert not ClinicianAccess(conn, key_path=key).has_pin()


def test_the_hash_is_peppered_with_the_device_key(conn: sqlite3.Connection, tmp_path: Path) -> None:
    key = tmp_path / "pin.key"
    access = ClinicianAccess(conn, key_path=key)
    access.set_pin("482916")
    stored, salt = conn.execute("SELECT hash, salt FROM clinician_pin").fetchone()
    # A copy of the database alone: the plain scrypt of the right PIN does not match it.
    plain = hashlib.scrypt(b"482916", salt=salt, n=2**14, r=8, p=1, maxmem=64 << 20, dklen=32)
    assert plain != bytes(stored)
    # Without the device's key the database's PIN cannot be checked at all.
    with pytest.raises(AccessDenied, match="key"):
        ClinicianAccess(conn, key_path=tmp_path / "other.key").verify("482916")
    access.verify("482916")


def test_an_old_unpeppered_pin_is_peppered_at_its_next_correct_entry(
    conn: sqlite3.Connection, tmp_path: Path
) -> None:
    import os

    salt = os.urandom(16)
    digest = hashlib.scrypt(b"4321", salt=salt, n=2**14, r=8, p=1, maxmem=64 << 20, dklen=32)
    conn.execute(
        "INSERT INTO clinician_pin (id, hash, salt, n, r, p) VALUES (1, ?, ?, 16384, 8, 1)",
        (digest, salt),
    )
    key = tmp_path / "pin.key"
    ClinicianAccess(conn, key_path=key).verify("4321")  # a device from before: still opens
    (pepper_id,) = conn.execute("SELECT pepper_id FROM clinician_pin").fetchone()
    assert pepper_id is not None and key.exists()
    ClinicianAccess(conn, key_path=key).verify("4321")
