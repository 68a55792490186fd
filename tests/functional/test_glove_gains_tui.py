"""The reading app's backend with a profile's electrode gains: what flowed, what was logged."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from app.reading.backend import ReadingMode, ReadingSettings
from drivers.glove.trace import render_trace
from tests.functional.test_tui_real_backend import Rig
from tests.unit.drivers.glove.trace_checks import DENSE_HZ

GAINS = (1.0, 0.5, 0.0, 1.0, 1.0, 1.0)


def test_a_profiles_gains_scale_what_flows_while_reading_and_are_logged(tmp_path: Path) -> None:
    settings = ReadingSettings(
        ReadingMode.BRAILLE, 120, 2.0, 2.0, "ana", ceiling_ma=3.0, electrode_gains=GAINS
    )
    rig = Rig(tmp_path, settings)
    try:
        assert rig.glove.driver.electrode_gains == GAINS
        t0 = time.monotonic()
        rig.backend.start()
        rig.wait_for(lambda: len(rig.words_presented()) >= 8, timeout_s=10.0)
        t1 = time.monotonic()
        trace = render_trace(rig.glove.sim, t0, t1, DENSE_HZ)
        peaks = [float(np.abs(trace.current_of(e)).max()) for e in range(6)]
        # "the quick brown fox jumps over a lazy": dots 2 and 3 are used often. Electrode 2
        # (dot 3, gain 0) carries nothing, electrode 1 (dot 2) at most half of the 2 mA.
        assert peaks[2] == 0.0 and not np.any(trace.voltage_v[2])
        assert 0.9 <= peaks[1] <= 1.0 + 1e-9
        assert 1.9 <= peaks[0] <= 2.0 + 1e-9
    finally:
        rig.close()
    [(profile_json,)] = rig.rows("SELECT profile_json FROM sessions")
    assert json.loads(str(profile_json))["electrode_gains"] == list(GAINS)
