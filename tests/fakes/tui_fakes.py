"""The TUI and plain-mode test rig: the real backend on fixed words, recording outputs, and a
slow synthesiser."""

from __future__ import annotations

import asyncio
import contextlib
import functools
import threading
import time
from collections.abc import Callable, Coroutine, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from app.demo import DemoWord
from app.reading.backend import ReadingMode
from app.reading.clinician import InMemoryPin
from app.reading.presenter_backend import PresenterReadingBackend
from app.reading.profiles import InMemoryProfiles, TuiProfile
from app.sessions.errors import CalibrationAborted
from app.tui.app import FingerEyeApp
from drivers.braille_out.base import BrailleOutput, RecordingBraille
from drivers.cells import Cell
from drivers.speech.base import RecordingSpeech, Utterance

# Cells as liblouis UEB grade 2 gives them for "This is a lot" (checked in test_tui_backend).
WORDS: tuple[DemoWord, ...] = (
    DemoWord("This", (0x20, 0x39), 0),
    DemoWord("is", (0x0A, 0x0E), 0),
    DemoWord("a", (0x01,), 0),
    DemoWord("lot", (0x07, 0x15, 0x1E), 1),
)

PIN = "246813"


class SlowSpeech(RecordingSpeech):
    """Records like RecordingSpeech but blocks in speak(), as rendering speech really does."""

    def __init__(self, render_s: float = 0.3) -> None:
        super().__init__()
        self.render_s = render_s

    def speak(self, text: str, interrupt: bool = True) -> Utterance:
        time.sleep(self.render_s)
        return super().speak(text, interrupt)


class RecordingStimulator:
    """Calibration's ``Stimulator`` recorded on the rig's braille output: each stimulus is the
    cell shown for its time (text "calibration"), the current asked for kept in ``presented``.
    The calibration tests on the real glove (test_tui_calibration) check what flowed."""

    def __init__(self, braille: BrailleOutput, ceiling_ma: float, stopped: threading.Event) -> None:
        self.braille = braille
        self.ceiling_ma = ceiling_ma
        self.stopped = stopped
        self.intensity_ma = 0.0
        self.presented: list[tuple[Cell, float]] = []  # (cell, intensity) of every stimulus

    def set_intensity_ma(self, intensity_ma: float, electrode: int | None = None) -> None:
        self.intensity_ma = max(0.0, min(self.ceiling_ma, intensity_ma))  # as the driver would

    def present_cell(self, cell: int, duration_s: float) -> None:
        if self.stopped.is_set():
            raise CalibrationAborted("stimulation stopped")
        self.braille.show((cell,), "calibration")
        self.presented.append((cell, self.intensity_ma))
        stopped = self.stopped.wait(duration_s)
        self.braille.clear()
        if stopped:
            raise CalibrationAborted("stimulation stopped")

    def stop(self) -> None:
        self.intensity_ma = 0.0
        self.braille.clear()


class RigBackend(PresenterReadingBackend):
    """The real presenter backend; only the calibration's stimulator is a recording one."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self._calibration_stop = threading.Event()
        self._rig_braille: BrailleOutput = args[1]
        super().__init__(*args, **kwargs)

    @contextlib.contextmanager
    def _calibration_stimulator(
        self, ceiling_ma: float, phase_width_us: int | None, pulse_rate_hz: float | None
    ) -> Iterator[RecordingStimulator]:
        if self.state().playing:
            self.pause()
        self._calibration_stop.clear()
        stimulator = RecordingStimulator(self._rig_braille, ceiling_ma, self._calibration_stop)
        try:
            yield stimulator
        finally:
            stimulator.stop()

    def emergency_stop(self, source: str = "tui") -> None:
        self._calibration_stop.set()
        super().emergency_stop(source)

    def close(self) -> None:
        self._calibration_stop.set()
        super().close()


@dataclass
class Rig:
    app: FingerEyeApp
    backend: RigBackend
    braille: RecordingBraille
    speech: RecordingSpeech
    profiles: InMemoryProfiles

    @property
    def spoken(self) -> list[str]:
        return self.speech.texts


def make_rig(
    words: Sequence[DemoWord] = WORDS,
    profiles: Sequence[TuiProfile] | None = None,
    speech: RecordingSpeech | None = None,
    self_voicing: bool = True,
    loader: Callable[[], Sequence[DemoWord]] | None = None,
    profile_name: str | None = None,
) -> Rig:
    braille = RecordingBraille()
    speech = speech or RecordingSpeech()
    store = InMemoryProfiles(
        profiles
        or [
            TuiProfile("Ana", reading_speed_wpm=300, intensity_ma=2.0, max_intensity_ma=4.0),
            TuiProfile("Ben", output_mode=ReadingMode.AUDIO, reading_speed_wpm=120),
        ]
    )
    # The real presenter backend ("read to me" pacing) on recording outputs: what users run.
    backend = RigBackend(loader or (lambda: list(words)), braille, speech)
    app = FingerEyeApp(
        backend,
        store,
        InMemoryPin(PIN),
        speech,
        self_voicing=self_voicing,
        profile_name=profile_name,
    )
    return Rig(app, backend, braille, speech, store)


async def settle(app: FingerEyeApp, pilot: object, seconds: float = 0.1) -> None:
    """Let the workers, the message queue and the announcer catch up."""
    await asyncio.sleep(seconds)
    await pilot.pause()  # type: ignore[attr-defined]
    await asyncio.to_thread(app.announcer.idle, 2.0)
    await pilot.pause()  # type: ignore[attr-defined]


async def until(predicate: Callable[[], bool], pilot: object, timeout_s: float = 5.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError("condition not reached in time")
        await pilot.pause(0.02)  # type: ignore[attr-defined]


def run_async(test: Callable[..., Coroutine[Any, Any, None]]) -> Callable[..., None]:
    """Run an async test function on a fresh event loop (no async pytest plugin is needed)."""

    @functools.wraps(test)
    def wrapper(*args: Any, **kwargs: Any) -> None:
        asyncio.run(asyncio.wait_for(test(*args, **kwargs), timeout=60))

    return wrapper
