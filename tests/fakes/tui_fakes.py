"""Fakes for the TUI and plain-mode tests: fixed words, a recording glove, a slow synthesiser."""

from __future__ import annotations

import asyncio
import functools
import time
from collections.abc import Callable, Coroutine, Sequence
from dataclasses import dataclass
from typing import Any

from app.demo import DemoWord
from app.tui.app import FingerEyeApp
from app.tui.backend import ReadingMode
from app.tui.clinician import InMemoryPin
from app.tui.demo_backend import DemoReadingBackend
from app.tui.profiles import InMemoryProfiles, TuiProfile
from drivers.braille_out.base import RecordingBraille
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


@dataclass
class Rig:
    app: FingerEyeApp
    backend: DemoReadingBackend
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
    backend = DemoReadingBackend(loader or (lambda: list(words)), braille, speech)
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
