"""The clinician PIN: scrypt hash only, rate-limited attempts that survive a restart, audit."""

from __future__ import annotations

import sqlite3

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
    for bad in ("12", "abcd", ""):
        with pytest.raises(AccessDenied):
            ClinicianAccess(conn).set_pin(bad)
    assert not ClinicianAccess(conn).has_pin()


def test_changing_the_pin_needs_the_current_one(conn: sqlite3.Connection) -> None:
    access = ClinicianAccess(conn)
    access.set_pin("1111")
    with pytest.raises(AccessDenied):
        access.set_pin("2222")
    with pytest.raises(AccessDenied):
        access.set_pin("2222", "9999")
    access.set_pin("2222", "1111")
    access.verify("2222")


def test_wrong_pins_lock_out_for_longer_each_time_even_after_restart(
    conn: sqlite3.Connection,
) -> None:
    clock = Clock()
    access = ClinicianAccess(conn, clock)
    access.set_pin("4321")
    for _ in range(2):
        with pytest.raises(AccessDenied) as info:
            access.verify("0000")
        assert not isinstance(info.value, PinLocked)
    with pytest.raises(PinLocked) as locked:
        access.verify("0000")
    assert locked.value.retry_after_s == pytest.approx(30.0)
    # Even the right PIN is refused during the lockout, and a new program instance knows it.
    restarted = ClinicianAccess(conn, clock)
    with pytest.raises(PinLocked):
        restarted.verify("4321")
    clock.t += 31
    with pytest.raises(PinLocked) as longer:
        restarted.verify("0000")
    assert longer.value.retry_after_s == pytest.approx(60.0)
    clock.t += 61
    restarted.verify("4321")  # the right PIN after the lockout works and resets the count
    with pytest.raises(AccessDenied) as again:
        restarted.verify("0000")
    assert not isinstance(again.value, PinLocked)


def test_changes_leave_an_audit_trail(conn: sqlite3.Connection) -> None:
    access = ClinicianAccess(conn)
    access.set_pin("5555")
    with pytest.raises(AccessDenied):
        access.verify("1234")
    access.audit("clinician", "export", "ana", {"format": "csv"})
    actions = [(a["action"], a["user"]) for a in access.audit_trail()]
    assert actions == [("pin_set", None), ("pin_rejected", None), ("export", "ana")]
    assert [a["detail"] for a in access.audit_trail("ana")] == [{"format": "csv"}]
