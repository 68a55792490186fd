"""On a real glove (FINGEREYE_HARDWARE=1, bus from FINGEREYE_GLOVE_BUS, default 1)."""

from __future__ import annotations

import os

import pytest

from drivers.bus import open_bus
from drivers.glove.selftest import selftest


@pytest.mark.hardware
def test_real_glove_passes_its_selftest() -> None:
    bus = open_bus(int(os.environ.get("FINGEREYE_GLOVE_BUS", "1")))
    try:
        report = selftest(bus, None)
    finally:
        bus.close()
    failed = [c for c in report["checks"] if not c["ok"]]
    assert report["ok"], failed
