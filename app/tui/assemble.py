"""Putting the default seams together for `fingereye tui`, `fingereye demo` and the plain mode.

This is the one place the lead swaps at merge time: the real presenter, profile store and
clinician check replace the in-memory defaults here, and nothing in the screens changes.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from app.output import warn
from app.tui.backend import ReadingBackend
from app.tui.clinician import InMemoryPin, NoClinicianPin, PinCheck
from app.tui.demo_backend import DemoReadingBackend, page_loader
from app.tui.profiles import InMemoryProfiles, ProfileSource, TuiProfile
from app.tui.speech_log import LoggedSpeech
from drivers.braille_out.base import BrailleOutput, NullBraille, RecordingBraille
from drivers.errors import MissingDriverDependency
from drivers.speech.base import EspeakSpeech, NullSpeech, SpeechOutput

PIN_ENV = "FINGEREYE_CLINICIAN_PIN"


@dataclass
class Seams:
    backend: ReadingBackend
    profiles: ProfileSource
    pin_check: PinCheck
    speech: SpeechOutput
    braille: BrailleOutput

    def close(self) -> None:
        self.backend.close()
        self.speech.close()
        self.braille.close()


def open_speech(enabled: bool = True, log_path: Path | None = None) -> SpeechOutput:
    """espeak-ng to the sound card (or its null sink), else silence; optionally logged."""
    speech: SpeechOutput = NullSpeech()
    if enabled and EspeakSpeech.check():
        try:
            speech = EspeakSpeech()
        except MissingDriverDependency as exc:
            # Said before the screen is taken; the app still runs (braille, or the user's own
            # screen reader) rather than refusing to start.
            warn(f"fingereye: no speech: {exc}")
    return LoggedSpeech(speech, log_path) if log_path else speech


def default_seams(
    speech_enabled: bool = True,
    speech_log: Path | None = None,
    braille_log: Path | None = None,
    page: str | Path | None = None,
    grade: int = 2,
    reading_speed_wpm: int | None = None,
) -> Seams:
    """The embedded default: the sample page, in-memory profiles, the PIN from the environment."""
    speech = open_speech(speech_enabled, speech_log)
    # The TUI owns the terminal, so braille never goes to it: a recording (to a file, for a
    # sighted helper or a test) or nothing, until the glove driver is merged.
    braille: BrailleOutput = RecordingBraille(braille_log) if braille_log else NullBraille()
    default = TuiProfile("default", braille_grade=grade)
    if reading_speed_wpm is not None:
        default = default.replace(reading_speed_wpm=reading_speed_wpm)
    profiles = InMemoryProfiles([default])
    backend = DemoReadingBackend(page_loader(page, grade), braille, speech)
    pin = os.environ.get(PIN_ENV, "")
    pin_check: PinCheck = InMemoryPin(pin) if pin else NoClinicianPin()
    return Seams(backend, profiles, pin_check, speech, braille)
