"""How much of what flowed the board simulator keeps: all of it, or a window and what is held.

The glove service's simulator keeps the last ``record_s`` seconds and whatever a client holds,
so hours of reading never pile up in its memory; a trace it can no longer give whole is refused,
never given with a hole in it (a safety check on it would pass wrongly).
"""

from __future__ import annotations

import pytest

from drivers.glove import GloveSimulator, ManualClock
from drivers.glove import registers as R
from drivers.glove.link import BoardLink
from drivers.glove.ring import IntRing

MASKS = (0b1, 0b11, 0b101, 0b110001, 0b111111)


def _board(record_s: float | None) -> tuple[GloveSimulator, BoardLink, ManualClock]:
    clock = ManualClock()
    sim = GloveSimulator(clock, sweat_drop=0.0, record_s=record_s)
    link = BoardLink(sim)
    link.write(R.CURRENT_LIMIT_UA, 5000)
    link.write_amplitudes({e: (33268, 32268) for e in range(6)})
    link.write(R.ARM, R.ARM_KEY)
    return sim, link, clock


def _read(link: BoardLink, clock: ManualClock, seconds: float, start: int = 0) -> int:
    """A reader reading: a new cell every 0.2 s, a heartbeat every 20 ms. Returns cells shown."""
    beats = round(seconds / 0.02)
    for k in range(beats):
        if k % 10 == 0:
            link.write(R.DOT_MASK, MASKS[(start + k // 10) % len(MASKS)])
        clock.advance(0.02)
        link.write(R.HEARTBEAT, (start * 10 + k) & 0xFF)
    return beats // 10


def _flowed(sim: GloveSimulator, t0_s: float, t1_s: float) -> list[tuple[int, int, float]]:
    return [(r.start_us, r.electrode, r.wave.peak_a) for r in sim.pulse_records(t0_s, t1_s)]


def test_a_kept_window_holds_no_more_than_its_seconds_and_gives_the_same_pulses() -> None:
    every, every_link, every_clock = _board(None)
    kept, kept_link, kept_clock = _board(10.0)
    for sim_link, clock in ((every_link, every_clock), (kept_link, kept_clock)):
        _read(sim_link, clock, 60.0)
    after_60 = len(kept.segments)
    _read(kept_link, kept_clock, 60.0, start=300)
    _read(every_link, every_clock, 60.0, start=300)
    now = kept_clock.now()
    # 5 cells a second: the whole record holds 600 cells' segments, the kept one ~10 s of them
    assert len(every.segments) >= 600
    assert len(kept.segments) <= 10 * 5 + 64 + 2
    assert abs(len(kept.segments) - after_60) <= 64  # no growth with the time it runs
    recent = _flowed(kept, now - 8.0, now)
    assert recent and recent == _flowed(every, now - 8.0, now)
    with pytest.raises(ValueError, match="hold the record first"):
        kept.pulse_records(now - 100.0, now)
    assert _flowed(every, now - 100.0, now)  # the unbounded board still has it all


def test_a_held_record_stays_whole_until_released_and_a_window_after() -> None:
    every, every_link, every_clock = _board(None)
    kept, kept_link, kept_clock = _board(10.0)
    t0 = kept_clock.now()
    hold = kept.hold_record(t0)
    for link, clock in ((every_link, every_clock), (kept_link, kept_clock)):
        _read(link, clock, 40.0)
    now = kept_clock.now()
    whole = _flowed(kept, t0, now)
    assert len(whole) > 1000 and whole == _flowed(every, t0, now)
    kept.release_record(hold)
    _read(kept_link, kept_clock, 5.0, start=200)
    assert _flowed(kept, t0, now) == whole  # still askable for record_s after the release
    _read(kept_link, kept_clock, 20.0, start=300)
    with pytest.raises(ValueError):
        kept.pulse_records(t0, now)


def test_the_heartbeat_ring_keeps_the_latest_values_oldest_first() -> None:
    ring = IntRing(3)
    assert list(ring) == [] and len(ring) == 0
    for value in (5, 6, 7, 8, 9):
        ring.append(value)
    assert list(ring) == [7, 8, 9] and len(ring) == 3
    ring.append(-1)
    ring.append(2**40)
    assert list(ring) == [9, 0, 2**32 - 1]
    with pytest.raises(ValueError):
        IntRing(0)


def test_the_board_keeps_every_heartbeat_gap_while_armed() -> None:
    sim, link, clock = _board(None)
    _read(link, clock, 1.0)
    gaps = list(sim.heartbeat_gaps_us)
    assert len(gaps) == 50 and set(gaps) <= {19_999, 20_000, 20_001}
