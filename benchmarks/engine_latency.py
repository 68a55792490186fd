"""Frame → first cell on the glove, and → first speech audio, through the whole app.

The TUI runs (Textual's headless driver, self-voicing on) on the reading engine as
``fingereye tui`` assembles it: the simulated fingertip camera over a real page, the follower,
the presenter, the glove driver on the board simulator (its heartbeat thread running) and
espeak-ng speech (the null sink where there is no sound card: its "first audio" is when the
clip was handed to it). For every word the follower reports, the clock starts when the frame
that reached it arrived from the camera (before the follower looked at it) and stops when the
glove driver took the word's first cell, and when the player started the word's audio.

Targets: first cell median <= 20 ms, p95 <= 40 ms; first speech audio median <= 60 ms,
p95 <= 120 ms.

usage: python -m benchmarks.engine_latency [PAGE] [LINES]
"""

from __future__ import annotations

import asyncio
import json
import os
import statistics
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path

from benchmarks._data import DATA

PAGE = DATA / "ocr" / "scans" / "phototest.tif"
TARGETS_MS = {"cell_median": 20, "cell_p95": 40, "audio_median": 60, "audio_p95": 120}


def _summary(ms: list[float]) -> dict[str, float | int]:
    if not ms:
        return {"n": 0}
    ms = sorted(ms)
    return {
        "median_ms": round(statistics.median(ms), 1),
        "p95_ms": round(ms[min(len(ms) - 1, round(0.95 * (len(ms) - 1)))], 1),
        "max_ms": round(ms[-1], 1),
        "n": len(ms),
    }


def measure(page: Path = PAGE, lines: int = 3) -> dict[str, object]:
    from app.reading.backend import ReadingMode, Tracking
    from app.reading.clinician import NoClinicianPin
    from app.reading.engine import ReadingSources, open_default_outputs, open_reading
    from app.reading.follow_backend import FollowReadingBackend
    from app.reading.page import FrameSources
    from app.reading.profiles import InMemoryProfiles, TuiProfile
    from app.tui.app import FingerEyeApp
    from drivers.braille_out.base import BrailleOutput
    from drivers.cells import Cell
    from drivers.speech.base import EspeakSpeech

    profile = TuiProfile("bench", output_mode=ReadingMode.BOTH, reading_speed_wpm=120)
    sources = ReadingSources(FrameSources(page=page, max_lines=lines), display=False)
    outputs = open_default_outputs(profile, profile.reading_settings(), sources)
    cells_at: list[tuple[str, float]] = []  # (word, when the glove driver took its first cell)
    audio_at: list[tuple[str, float]] = []  # (word, when its audio started)

    glove = outputs.braille

    class TimedGlove(BrailleOutput):
        name = "timed"

        def __init__(self) -> None:
            self.cells_at_once = glove.cells_at_once
            self.cell_count = glove.cell_count
            self._last: str | None = None

        @classmethod
        def check(cls) -> bool:
            return True

        def show(self, cells: Sequence[Cell], text: str | None = None) -> None:
            glove.show(cells, text)
            if cells and text != self._last:
                cells_at.append((text or "", time.monotonic()))
            self._last = text if cells else self._last

        def clear(self) -> None:
            self._last = None
            glove.clear()

        def close(self) -> None:
            glove.close()

    speech = outputs.speech
    if isinstance(speech, EspeakSpeech):
        real_speak = speech.speak

        def speak(text: str, interrupt: bool = True):  # type: ignore[no-untyped-def]
            utterance = real_speak(text, interrupt)
            first = speech.player.first_audio_t_s
            if utterance.played and first is not None:
                audio_at.append((text, first))
            return utterance

        speech.speak = speak  # type: ignore[method-assign]
    outputs.braille = TimedGlove()
    reading = open_reading(profile, sources, outputs=outputs)
    backend = reading.backend
    app = FingerEyeApp(backend, InMemoryProfiles([profile]), NoClinicianPin(), outputs.speech)

    async def run() -> None:
        async with app.run_test(size=(100, 40)) as pilot:
            deadline = time.monotonic() + 120
            while not backend.state().loaded:
                assert time.monotonic() < deadline, "the page did not load"
                await pilot.pause(0.05)
            await pilot.press("p")
            while backend.state().tracking is not Tracking.END:
                assert time.monotonic() < deadline, "the simulated reading did not end"
                await pilot.pause(0.1)
            await pilot.pause(0.5)
            app.exit()

    asyncio.run(run())
    assert isinstance(backend, FollowReadingBackend)
    words = list(backend.word_frames)
    reading.close()
    cell_ms = _match(words, cells_at)
    audio_ms = _match(words, audio_at)
    return {
        "page": str(page.name),
        "lines": lines,
        "speech": speech.name if not hasattr(speech, "player") else speech.player.name,
        "frame_to_first_cell": _summary(cell_ms),
        "frame_to_first_speech_audio": _summary(audio_ms),
        "words_followed": len(words),
        "targets_ms": TARGETS_MS,
        "load": open("/proc/loadavg").read().split()[:3] if os.path.exists("/proc/loadavg") else [],
    }


def _match(words: list[tuple[str, float]], outs: list[tuple[str, float]]) -> list[float]:
    """For each followed word, the first output of that word after its frame arrived."""
    ms: list[float] = []
    j = 0
    for text, t_frame in words:
        k = j
        while k < len(outs) and not (outs[k][0] == text and outs[k][1] >= t_frame):
            k += 1
        if k < len(outs) and outs[k][1] - t_frame < 2.0:
            ms.append((outs[k][1] - t_frame) * 1000)
            j = k + 1
    return ms


def main() -> dict[str, object]:
    page = Path(sys.argv[1]) if len(sys.argv) > 1 else PAGE
    lines = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    return measure(page, lines)


if __name__ == "__main__":
    threading.current_thread().name = "bench"
    print(json.dumps(main(), indent=2))
