"""Short earcons, generated with numpy: a reader hears line ends and lost tracking without words.

Each earcon is a few sine tones with raised-cosine edges (no clicks), short enough (≤ 200 ms) not
to hold up reading, and distinct in pitch contour: falling for a line end, rising for the next
line, a low triple pulse for tracking lost, a longer falling run for the end of the page.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from drivers.audio_out import AudioClip
from drivers.errors import DriverError

SAMPLE_RATE_HZ = 22050
FADE_MS = 5.0

# name -> (frequency_hz, tone_ms, gap_ms) per tone
EARCONS: dict[str, tuple[tuple[float, float, float], ...]] = {
    "line_end": ((880.0, 60.0, 10.0), (660.0, 70.0, 0.0)),
    "next_line": ((660.0, 60.0, 10.0), (880.0, 70.0, 0.0)),
    "tracking_lost": ((220.0, 45.0, 25.0), (220.0, 45.0, 25.0), (220.0, 45.0, 0.0)),
    "page_end": ((988.0, 50.0, 10.0), (784.0, 50.0, 10.0), (587.0, 80.0, 0.0)),
    # Finger guidance: drifting above the line is a high tick, below a low one (pitch says
    # which way to move back), and regained tracking two quick rising tones.
    "drift_above": ((1320.0, 60.0, 0.0),),
    "drift_below": ((330.0, 60.0, 0.0),),
    "tracking_recovered": ((440.0, 35.0, 10.0), (660.0, 35.0, 0.0)),
}


class UnknownEarcon(DriverError):
    """No earcon of that name."""


def _tone(frequency_hz: float, duration_ms: float, sample_rate: int) -> np.ndarray:
    n = round(sample_rate * duration_ms / 1000.0)
    t = np.arange(n) / sample_rate
    wave = np.sin(2 * np.pi * frequency_hz * t)
    fade = min(n // 2, round(sample_rate * FADE_MS / 1000.0))
    if fade:
        ramp = 0.5 - 0.5 * np.cos(np.linspace(0.0, np.pi, fade))
        wave[:fade] *= ramp
        wave[-fade:] *= ramp[::-1]
    result: np.ndarray = wave
    return result


@lru_cache(maxsize=32)
def earcon(name: str, volume: float = 0.5, sample_rate: int = SAMPLE_RATE_HZ) -> AudioClip:
    """The earcon ``name`` as mono 16-bit audio.

    Args:
        name: one of :data:`EARCONS`.
        volume: 0-1 of full scale.
        sample_rate: samples per second.
    """
    if name not in EARCONS:
        raise UnknownEarcon(f"no earcon {name!r}; known: {', '.join(sorted(EARCONS))}")
    volume = min(max(float(volume), 0.0), 1.0)
    parts = []
    for frequency_hz, tone_ms, gap_ms in EARCONS[name]:
        parts.append(_tone(frequency_hz, tone_ms, sample_rate))
        parts.append(np.zeros(round(sample_rate * gap_ms / 1000.0)))
    samples = np.concatenate(parts) * volume * 32767.0
    return AudioClip(samples.astype(np.int16), sample_rate)
