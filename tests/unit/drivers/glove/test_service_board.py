"""The simulated board's record as the glove service hands it out: after a long reading it
still fits one protocol line (every client asks for it when it closes), and every gap is there
for a benchmark that asks for the file."""

from __future__ import annotations

import json
from pathlib import Path

from drivers.glove import protocol as P
from drivers.glove.sim_board import board_summary
from drivers.glove.simulator import GloveSimulator

HALF_AN_HOUR_OF_BEATS = 30 * 60 * 200  # one every 5 ms


def test_the_boards_record_of_a_long_reading_fits_one_reply_and_the_gaps_go_to_a_file(
    tmp_path: Path,
) -> None:
    sim = GloveSimulator()
    sim.heartbeat_gaps_us.extend([5000] * (HALF_AN_HOUR_OF_BEATS - 1) + [34_514])
    sim.max_heartbeat_gap_us = 34_514

    reply = board_summary(sim)
    line = P.encode({"id": 1, "ok": True, "result": reply})
    assert len(line) < P.MAX_LINE_BYTES / 100  # was every gap: 2 MB, past the 1 MiB limit
    assert reply["heartbeats"] == HALF_AN_HOUR_OF_BEATS
    assert reply["max_heartbeat_gap_us"] == 34_514
    assert "heartbeat_gaps_us" not in reply

    path = tmp_path / "gaps.json"
    asked = board_summary(sim, str(path))
    assert asked["heartbeat_gaps_path"] == str(path)
    gaps = json.loads(path.read_text())
    assert len(gaps) == HALF_AN_HOUR_OF_BEATS and max(gaps) == 34_514
