"""The trace checks now live in drivers/glove/trace_checks.py (the soak benchmark uses them too);
kept here so that tests importing them from their old place keep working."""

from __future__ import annotations

from drivers.glove.trace_checks import (  # noqa: F401
    DENSE_HZ,
    electrode_peak_ma,
    first_activity_s,
    last_activity_s,
    max_abs,
    plateaus,
    pulse_charges,
    pulse_peaks,
)
