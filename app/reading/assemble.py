"""Putting the seams together for `fingereye tui`, `fingereye demo` and the plain mode.

This is the one place that chooses implementations: :func:`default_seams` builds the real ones
(the presenter on the glove, simulated or on an I2C bus, and speech; the session log; the
clinician PIN of the session log), :func:`in_memory_seams` the in-memory ones tests use.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

from app.errors import BadInput
from app.output import warn
from app.reading.backend import ReadingBackend
from app.reading.clinician import InMemoryPin, NoClinicianPin, PinCheck
from app.reading.demo_backend import DemoReadingBackend, page_loader
from app.reading.profiles import InMemoryProfiles, ProfileSource, TuiProfile
from app.reading.speech_log import LoggedSpeech
from app.voice.seam import VoiceSeam
from drivers.braille_out.base import BrailleOutput, NullBraille, RecordingBraille
from drivers.cells import Cell
from drivers.errors import MissingDriverDependency
from drivers.speech.base import EspeakSpeech, NullSpeech, SpeechOutput

if TYPE_CHECKING:
    from app.voice.control import Recognizer
    from drivers.audio_in import AudioSource

PIN_ENV = "FINGEREYE_CLINICIAN_PIN"


class Closable(Protocol):
    def close(self) -> None: ...


@dataclass
class Seams:
    backend: ReadingBackend
    profiles: ProfileSource
    pin_check: PinCheck
    speech: SpeechOutput
    braille: BrailleOutput
    voice: VoiceSeam | None = None
    store: Closable | None = None  # the profile store's connection

    def close(self) -> None:
        try:
            if self.voice is not None:
                self.voice.close()
            self.backend.close()
            self.speech.close()
        finally:
            self.braille.close()  # the glove: every electrode at zero, whatever happened
            if self.store is not None:
                self.store.close()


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


class TeeBraille(BrailleOutput):
    """The glove, and a recording of what it was given (the hidden ``--braille-log``)."""

    name = "tee"

    def __init__(self, first: BrailleOutput, second: BrailleOutput) -> None:
        self.first, self.second = first, second
        self.description = first.description
        self.cells_at_once = first.cells_at_once
        self.cell_count = first.cell_count

    @classmethod
    def check(cls) -> bool:
        return True

    def show(self, cells: Sequence[Cell], text: str | None = None) -> None:
        self.first.show(cells, text)  # the glove first: a refused cell is not recorded
        self.second.show(cells, text)

    def clear(self) -> None:
        self.first.clear()
        self.second.clear()

    def close(self) -> None:
        try:
            self.first.close()
        finally:
            self.second.close()


def default_seams(
    speech_enabled: bool = True,
    speech_log: Path | None = None,
    braille_log: Path | None = None,
    page: str | Path | None = None,
    grade: int | None = None,
    reading_speed_wpm: int | None = None,
    bus: int | None = None,
    user: str | None = None,
    comfort_minutes: float | None = None,
    profile_name: str | None = None,
    voice: bool = True,
    always_listening: bool = False,
    microphone_wav: Path | None = None,
    language: str | None = None,
) -> Seams:
    """The real parts: the device's profiles, the presenter on the glove (the simulator unless
    ``bus`` is given) and speech, every reading session in the log, the session log's clinician
    PIN, and voice control on the microphone (or on ``microphone_wav``, a recording played in
    real time as if spoken into it: benchmarks and tests on machines without a sound card).

    An unknown ``profile_name`` or a profile the glove cannot take raises ``BadInput`` before
    anything is opened. ``language`` (``--lang``) overrides the profile's for this run.
    """
    from app import paths
    from app.presenter import PresenterSettings
    from app.reading.clinician import StoredPin
    from app.reading.live_session import DEFAULT_COMFORT_INTERVAL_S, SessionConfig
    from app.reading.presenter_backend import PresenterReadingBackend, glove_settings
    from app.reading.store_profiles import StoreProfiles
    from drivers.braille_out.glove import GloveBraille
    from drivers.glove.settings import SettingsError, StimulationSettings

    db_path = paths.database_path()
    overrides = {} if reading_speed_wpm is None else {"reading_speed_wpm": reading_speed_wpm}
    profiles = StoreProfiles(db_path, overrides)
    try:
        default = profiles.default_name()  # a device without profiles gets "default" here
        name = profile_name or default
        profile = profiles.get(name)  # BadInput: one line, exit 5
        settings = profile.reading_settings()
        try:
            stim = glove_settings(StimulationSettings(), settings)
        except SettingsError as exc:
            raise BadInput(f"profile {name}: {exc}") from None
    except BaseException:
        profiles.close()
        raise
    voice_parts: tuple[AudioSource, Recognizer | None] | None = None
    if voice:
        from app.voice.control import prepare_voice

        if microphone_wav is not None:
            from app.voice.process import ProcessRecognizer
            from drivers.audio_in import ArraySource, RecordingError, read_recording

            try:
                samples = read_recording(microphone_wav)
            except RecordingError as exc:
                raise BadInput(str(exc)) from None
            voice_parts = (ArraySource(samples), ProcessRecognizer())
        else:
            voice_parts = prepare_voice()  # its recogniser loads in a process of its own
    speech = open_speech(speech_enabled, speech_log)
    try:
        glove = GloveBraille.open(bus, stim)
    except SettingsError as exc:  # e.g. eight electrode gains for a six-electrode glove
        speech.close()
        if voice_parts is not None:
            source, recognizer = voice_parts
            source.close()
            close = getattr(recognizer, "close", None)  # the child process, when there is one
            if close is not None:
                close()
        raise BadInput(f"profile {name}: {exc}") from None
    braille: BrailleOutput = glove
    if braille_log:
        braille = TeeBraille(glove, RecordingBraille(braille_log))
    comfort_s = DEFAULT_COMFORT_INTERVAL_S if comfort_minutes is None else comfort_minutes * 60
    session = SessionConfig(
        db_path,
        user=user,
        comfort_interval_s=comfort_s or None,
        page=str(page or "sample page"),
    )
    from profiles import languages

    reading_language = language or profile.language
    from app import i18n

    i18n.use(languages.primary(reading_language).code)  # the app's words in the reader's language
    presenter_settings = PresenterSettings(
        mode=settings.mode.value,
        reading_speed_wpm=settings.speed_wpm,
        grade=grade or profile.braille_grade,
        code=profile.braille_code,
        speech_rate_wpm=profile.speech_rate_wpm,
        speech_volume=profile.speech_volume if profile.speech_volume is not None else 1.0,
        speech_voice=languages.voice_for(reading_language, profile.speech_voice or "en-us"),
        language=languages.primary(reading_language).code,
    )
    backend = PresenterReadingBackend(
        page_loader(page, grade or profile.braille_grade, profile.braille_code, reading_language),
        braille,
        speech,
        driver=glove.driver,
        settings=settings,
        presenter_settings=presenter_settings,
        session=session,
        glove_name="simulated" if bus is None else f"i2c-{bus}",
    )
    voice_control: VoiceSeam | None = None
    if voice_parts is not None:
        from app.voice.control import VoiceControl

        source, recognizer = voice_parts
        voice_control = VoiceControl(
            backend,
            speech,
            source=source,
            always_listening=always_listening,
            recognizer=recognizer,
        )
    return Seams(backend, profiles, StoredPin(db_path), speech, braille, voice_control, profiles)


def in_memory_seams(
    speech_enabled: bool = True,
    speech_log: Path | None = None,
    braille_log: Path | None = None,
    page: str | Path | None = None,
    grade: int = 2,
    reading_speed_wpm: int | None = None,
) -> Seams:
    """For tests: the sample page, in-memory profiles, the PIN from the environment."""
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
