"""One reading engine under every front end: :func:`open_reading` assembles a reading session.

A session is a frame source → the fingertip follower → the presenter → the outputs, built from a
profile and the hardware found. The TUI, the plain mode, ``fingereye demo`` (TUI and headless)
and ``fingereye follow --mode`` all call it. "Read to me" is the same presenter and outputs with
page pacing in place of the finger (no camera: the page read aloud or brailled at the profile's
speed).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from app.braille import BrailleTranslator
from app.demo import DemoWord
from app.errors import BadInput
from app.presenter import PresenterSettings
from app.reading.backend import ReadingSettings
from app.reading.follow_backend import FollowReadingBackend
from app.reading.live_session import SessionConfig
from app.reading.outputs import Outputs, open_outputs, open_speech
from app.reading.page import FollowPage, FrameSources, open_page
from app.reading.presenter_backend import PresenterReadingBackend, WordLoader, glove_settings
from app.reading.profiles import TuiProfile

#: The two ways of reading: the finger drives, or the page is read to the user.
FOLLOW = "follow"
READ_TO_ME = "read-to-me"
MODES = (FOLLOW, READ_TO_ME)


@dataclass(frozen=True)
class ReadingSources:
    """What the session reads from and where it goes."""

    frames: FrameSources = field(default_factory=FrameSources)
    reading: str = FOLLOW  # or READ_TO_ME
    bus: int | None = None  # the glove on this I2C bus; None: the board simulator
    speech: bool = True
    speech_log: Path | None = None
    speech_wav: Path | None = None  # what is said also written as WAV files, for checks by ear
    braille_log: Path | None = None
    display: bool = True  # a BrlAPI display when brltty runs
    close_view_ocr: bool | None = None  # None: for real cameras only (not the simulator)
    user: str | None = None  # whose limits the glove service holds (None: the profile's name)
    language: str | None = None  # --lang for this run (None: the profile's)


@dataclass
class Reading:
    """An open reading session: the backend the front ends drive and the outputs it owns."""

    backend: PresenterReadingBackend
    outputs: Outputs

    def close(self) -> None:
        try:
            self.backend.close()
        finally:
            self.outputs.close()


def reading_language(profile: TuiProfile, sources: ReadingSources | None = None) -> str:
    """The language setting this session reads in (``de``, ``de+en``): --lang, else the
    profile's. Following a finger needs the page's language up front, so ``auto`` there is
    detected by the "read to me" loader only and otherwise reads as the default."""
    from profiles import languages

    setting = (sources.language if sources is not None else None) or profile.language
    if setting == languages.AUTO and (sources is None or sources.reading != READ_TO_ME):
        return languages.DEFAULT
    return setting


def presenter_settings(
    profile: TuiProfile, settings: ReadingSettings, language: str | None = None
) -> PresenterSettings:
    """The presenter's settings for a profile (mode, speed, braille code and language,
    speech)."""
    from profiles import languages

    language = language or profile.language
    if language == languages.AUTO:
        language = languages.DEFAULT
    return PresenterSettings(
        mode=settings.mode.value,
        reading_speed_wpm=settings.speed_wpm,
        grade=profile.braille_grade,
        code=profile.braille_code,
        speech_rate_wpm=profile.speech_rate_wpm,
        speech_volume=profile.speech_volume if profile.speech_volume is not None else 1.0,
        speech_voice=languages.voice_for(language, profile.speech_voice or "en-us"),
        language=languages.primary(language).code,
    )


def open_default_outputs(
    profile: TuiProfile, settings: ReadingSettings, sources: ReadingSources
) -> Outputs:
    """The glove with the profile's limits (``BadInput`` if it cannot take them), speech, and
    whatever else is found."""
    from app.commands.glove import open_glove
    from drivers.glove.settings import SettingsError, StimulationSettings

    try:
        stim = glove_settings(StimulationSettings(), settings)
    except SettingsError as exc:
        raise BadInput(f"profile {profile.name}: {exc}") from None
    speech = open_speech(sources.speech, sources.speech_log, sources.speech_wav)
    try:
        # through the glove service, which holds every request to this user's limits
        glove = open_glove(sources.bus, user=sources.user or profile.name, settings=stim)
    except BaseException:  # e.g. eight electrode gains for a six-electrode glove (BadInput)
        speech.close()
        raise
    return open_outputs(
        glove,
        speech,
        braille_log=sources.braille_log,
        bus=sources.bus,
        mode=settings.mode.value,
        reading_speed_wpm=settings.speed_wpm,
        display=sources.display,
    )


def open_reading(
    profile: TuiProfile,
    sources: ReadingSources | None = None,
    *,
    outputs: Outputs | None = None,
    session: SessionConfig | None = None,
    read_page_first: bool = False,
) -> Reading:
    """Assemble a reading session for ``profile``.

    Args:
        profile: the reader's profile (mode, speed, braille code, the glove's limits).
        sources: frames and hardware; by default the simulated finger over the sample page.
        outputs: open outputs to use (tests pass recording ones); by default they are found.
        session: where the session is logged (None: not logged).
        read_page_first: read the page (OCR, seconds of full CPU) before the glove is opened
            and armed, so its heartbeat never competes with the OCR (the headless runs, which
            have nothing to say meanwhile); the screens read it in a worker after opening.

    Raises:
        BadInput: the profile's settings are ones the glove cannot take.
    """
    sources = sources or ReadingSources()
    if sources.reading not in MODES:
        raise BadInput(f"reading {sources.reading!r} is not one of {', '.join(MODES)}")
    settings = profile.reading_settings()
    early = _read_early(profile, settings, sources) if read_page_first else None
    if outputs is None:
        outputs = open_default_outputs(profile, settings, sources)
    try:
        backend = _backend(profile, settings, sources, outputs, session, early)
    except BaseException:
        outputs.close()
        raise
    return Reading(backend, outputs)


def _backend(
    profile: TuiProfile,
    settings: ReadingSettings,
    sources: ReadingSources,
    outputs: Outputs,
    session: SessionConfig | None,
    early: Callable[[], Any] | None = None,
) -> PresenterReadingBackend:
    from app.languages import ocr_languages
    from profiles import languages

    lang = reading_language(profile, sources)
    braille_lang = languages.primary(lang).code if lang != languages.AUTO else languages.DEFAULT
    ocr_lang = ocr_languages(lang).tesseract if lang != languages.AUTO else "eng"
    driver = outputs.driver
    common: dict[str, Any] = {
        "driver": driver,  # the glove service's client (or an in-process driver)
        "settings": settings,
        "presenter_settings": presenter_settings(profile, settings, lang),
        "session": session,
        "glove_name": outputs.glove_name,
    }
    backend: PresenterReadingBackend
    if sources.reading == READ_TO_ME:
        loader = early or page_loader(
            sources.frames.page, profile.braille_grade, profile.braille_code, lang
        )
        backend = PresenterReadingBackend(loader, outputs.braille, outputs.speech, **common)
    else:
        frames = sources.frames
        # The page is read in a plain child process (spawned in load(), a worker): no
        # multiprocessing, so no resource tracker beside the app (the close-view reader below
        # is a multiprocessing pool: it starts the tracker here, before a full-screen UI has
        # replaced our stderr).

        def open_followed_page() -> FollowPage:
            translator = BrailleTranslator(
                profile.braille_grade, profile.braille_code, braille_lang
            )
            return open_page(frames, translator, settings.speed_wpm, lang=ocr_lang)

        ocr = sources.close_view_ocr
        reader = None
        if ocr or (ocr is None and not frames.simulated):
            from vision.page_model import WordOcrWorker

            reader = WordOcrWorker(lang=ocr_lang)
        backend = FollowReadingBackend(
            early or open_followed_page,
            outputs.braille,
            outputs.speech,
            word_reader=reader,
            **common,
        )
    for listener in outputs.listeners:
        backend.presenter.add_listener(listener)
    if outputs.display is not None:
        outputs.display.start_keys(backend.presenter.command)
    return backend


def _read_early(
    profile: TuiProfile, settings: ReadingSettings, sources: ReadingSources
) -> Callable[[], Any]:
    """Read the page now; returns what the backend's load() calls (it re-raises a failure, so
    the reader hears about a bad page the usual way, once the outputs are open)."""
    try:
        from app.languages import ocr_languages
        from profiles import languages

        lang = reading_language(profile, sources)
        if sources.reading == READ_TO_ME:
            grade, code = profile.braille_grade, profile.braille_code
            done: Any = list(page_loader(sources.frames.page, grade, code, lang)())
        else:
            translator = BrailleTranslator(
                profile.braille_grade, profile.braille_code, languages.primary(lang).code
            )
            done = open_page(
                sources.frames, translator, settings.speed_wpm, lang=ocr_languages(lang).tesseract
            )
    except Exception as exc:
        failure = exc

        def fail() -> Any:
            raise failure

        return fail
    return lambda: done


def page_loader(
    page: str | Path | None = None, grade: int = 2, code: str = "ueb", language: str = "en"
) -> WordLoader:
    """ "Read to me"'s words: a page image's, by default the bundled sample's (OCR takes about a
    second: the backend calls it in a worker)."""

    def load() -> Sequence[DemoWord]:
        from app.demo import page_words, sample_page_path

        return page_words(Path(page) if page else sample_page_path(), grade, code, language)

    return load
