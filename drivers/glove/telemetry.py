"""Per-second, per-electrode telemetry from the sensed pulses (what the session log stores)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from drivers.glove.events import ElectrodeSecond, TelemetrySecond


@dataclass
class _Second:
    pulses: int = 0
    samples: int = 0
    sum_ma: float = 0.0
    sum_v: float = 0.0
    max_ma: float = 0.0
    max_v: float = 0.0


class TelemetryRecorder:
    """Adds up sensed pulses per electrode and closes a :class:`TelemetrySecond` each second."""

    def __init__(self, electrodes: int, now_s: float) -> None:
        self._seconds = [_Second() for _ in range(electrodes)]
        self._second_start = math.floor(now_s)

    def restart(self, now_s: float) -> None:
        self._seconds = [_Second() for _ in self._seconds]
        self._second_start = math.floor(now_s)

    def add(self, electrode: int, pulses: int, current_ma: float, voltage_v: float,
            peak_ma: float) -> None:  # fmt: skip
        """One sense reading that covered ``pulses`` new pulses on the electrode."""
        sec = self._seconds[electrode]
        sec.pulses += pulses
        sec.samples += 1
        sec.sum_ma += abs(current_ma)
        sec.sum_v += abs(voltage_v)
        sec.max_ma = max(sec.max_ma, peak_ma, abs(current_ma))
        sec.max_v = max(sec.max_v, abs(voltage_v))

    def roll(self, now_s: float) -> TelemetrySecond | None:
        """The finished second's record once ``now_s`` is past it (None if nothing pulsed)."""
        second = math.floor(now_s)
        if second <= self._second_start:
            return None
        rows = []
        for e, sec in enumerate(self._seconds):
            if sec.pulses:
                mean_ma = sec.sum_ma / sec.samples
                mean_v = sec.sum_v / sec.samples
                z_kohm = mean_v / mean_ma if mean_ma > 0.02 else None
                rows.append(
                    ElectrodeSecond(e, sec.pulses, mean_ma, sec.max_ma, mean_v, sec.max_v, z_kohm)
                )
        record = TelemetrySecond(float(self._second_start), tuple(rows)) if rows else None
        self.restart(now_s)
        return record
