"""Putting the seams together for `fingereye tui`, `fingereye demo` and the plain mode.

:func:`default_seams` gives a front end everything it drives: the reading session from
:func:`app.reading.engine.open_reading` (the one assembly of frames, follower, presenter and
outputs), the device's profiles, the session log's clinician PIN and voice control.
:func:`in_memory_seams` is the same engine on recording outputs and in-memory profiles.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

from app.errors import BadInput
from app.reading.backend import ReadingBackend
from app.reading.clinician import InMemoryPin, NoClinicianPin, PinCheck
from app.reading.engine import READ_TO_ME, Reading, ReadingSources
from app.reading.outputs import TeeBraille, open_speech
from app.reading.page import FrameSources
from app.reading.profiles import InMemoryProfiles, ProfileSource, TuiProfile
from app.voice.seam import VoiceSeam
from drivers.braille_out.base import BrailleOutput, NullBraille, RecordingBraille
from drivers.speech.base import SpeechOutput

if TYPE_CHECKING:
    from app.voice.control import Recognizer
    from drivers.audio_in import AudioSource

__all__ = ["PIN_ENV", "Seams", "TeeBraille", "default_seams", "in_memory_seams", "open_speech"]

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
    reading: Reading | None = None  # the engine's session (it owns backend and outputs)

    def close(self) -> None:
        try:
            if self.voice is not None:
                self.voice.close()
            if self.reading is not None:
                self.reading.close()  # the backend, then the outputs (the glove at zero)
            else:
                try:
                    self.backend.close()
                    self.speech.close()
                finally:
                    self.braille.close()
        finally:
            if self.store is not None:
                self.store.close()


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
    sources: ReadingSources | None = None,
    speech_wav: Path | None = None,
    language: str | None = None,
) -> Seams:
    """The real parts: the device's profiles, the reading engine (by default the simulated
    finger over ``page``, on the glove — the simulator unless ``bus`` — and speech), every
    reading session in the log, the session log's clinician PIN, and voice control on the
    microphone (or on ``microphone_wav``, a recording played in real time as if spoken into it:
    benchmarks and tests on machines without a sound card). ``sources``, when given, replaces
    ``page``, ``bus``, ``speech_enabled`` and the logs.

    An unknown ``profile_name`` or a profile the glove cannot take raises ``BadInput`` before
    anything is opened. ``language`` (``--lang``) overrides the profile's for this run.
    """
    from app import paths
    from app.reading.clinician import StoredPin
    from app.reading.engine import open_reading
    from app.reading.live_session import DEFAULT_COMFORT_INTERVAL_S, SessionConfig
    from app.reading.store_profiles import StoreProfiles

    sources = sources or ReadingSources(
        FrameSources(page=Path(page) if page else None),
        bus=bus,
        speech=speech_enabled,
        speech_log=speech_log,
        speech_wav=speech_wav,
        braille_log=braille_log,
        user=user,
    )
    if language is not None:
        sources = dataclasses.replace(sources, language=language)
    db_path = paths.database_path()
    overrides = {} if reading_speed_wpm is None else {"reading_speed_wpm": reading_speed_wpm}
    profiles = StoreProfiles(db_path, overrides)
    try:
        default = profiles.default_name()  # a device without profiles gets "default" here
        name = profile_name or default
        profile = profiles.get(name)  # BadInput: one line, exit 5
        if grade:
            profile = profile.replace(braille_grade=grade)
    except BaseException:
        profiles.close()
        raise
    voice_parts = _voice_parts(microphone_wav) if voice else None
    if voice_parts is not None:
        from app.voice.enroll import with_enrolled_voice

        # the reader's own voice, when enrolled, checks what the decoder heard
        source_in, recognizer_in = voice_parts
        try:
            voice_parts = (source_in, with_enrolled_voice(recognizer_in, db_path, profile.name))
        except BaseException:
            profiles.close()
            _close_voice_parts(voice_parts)
            raise
    comfort_s = DEFAULT_COMFORT_INTERVAL_S if comfort_minutes is None else comfort_minutes * 60
    session = SessionConfig(
        db_path,
        user=user,
        comfort_interval_s=comfort_s or None,
        page=str(sources.frames.page or sources.frames.description),
        voice_answers=voice_parts is not None and voice_parts[1] is not None,
    )
    from app import i18n
    from app.reading.engine import reading_language
    from profiles import languages

    # the app's own words in the reader's language
    i18n.use(languages.primary(reading_language(profile, sources)).code)
    try:
        reading = open_reading(profile, sources, session=session)
    except BaseException:
        profiles.close()
        if voice_parts is not None:
            _close_voice_parts(voice_parts)
        raise
    voice_control: VoiceSeam | None = None
    if voice_parts is not None:
        from app.voice.control import VoiceControl

        source, recognizer = voice_parts
        voice_control = VoiceControl(
            reading.backend,
            reading.outputs.speech,
            source=source,
            always_listening=always_listening,
            recognizer=recognizer,
        )
    out = reading.outputs
    return Seams(
        reading.backend, profiles, StoredPin(db_path), out.speech, out.braille, voice_control,
        profiles, reading,
    )  # fmt: skip


def _voice_parts(microphone_wav: Path | None) -> tuple[AudioSource, Recognizer | None]:
    """The microphone (or a recording played as if spoken into it) and its recogniser."""
    if microphone_wav is None:
        from app.voice.control import prepare_voice

        return prepare_voice()  # its recogniser loads in a process of its own
    from app.voice.process import ProcessRecognizer
    from drivers.audio_in import ArraySource, RecordingError, read_recording

    try:
        samples = read_recording(microphone_wav)
    except RecordingError as exc:
        raise BadInput(str(exc)) from None
    return ArraySource(samples), ProcessRecognizer(start_now=False)  # started with voice


def _close_voice_parts(parts: tuple[AudioSource, Recognizer | None]) -> None:
    source, recognizer = parts
    source.close()
    close = getattr(recognizer, "close", None)  # the child process, when there is one
    if close is not None:
        close()


def in_memory_seams(
    speech_enabled: bool = True,
    speech_log: Path | None = None,
    braille_log: Path | None = None,
    page: str | Path | None = None,
    grade: int = 2,
    reading_speed_wpm: int | None = None,
    speech_wav: Path | None = None,
) -> Seams:
    """For tests: the real engine ("read to me" on the page) on a recording braille output,
    in-memory profiles, the PIN from the environment."""
    from app.reading.engine import open_reading
    from app.reading.outputs import Outputs

    speech = open_speech(speech_enabled, speech_log, speech_wav)
    braille: BrailleOutput = RecordingBraille(braille_log) if braille_log else NullBraille()
    default = TuiProfile("default", braille_grade=grade)
    if reading_speed_wpm is not None:
        default = default.replace(reading_speed_wpm=reading_speed_wpm)
    profiles = InMemoryProfiles([default])
    sources = ReadingSources(FrameSources(page=Path(page) if page else None), reading=READ_TO_ME)
    reading = open_reading(default, sources, outputs=Outputs(braille, speech))
    pin = os.environ.get(PIN_ENV, "")
    pin_check: PinCheck = InMemoryPin(pin) if pin else NoClinicianPin()
    return Seams(reading.backend, profiles, pin_check, speech, braille, reading=reading)
