"""The TUI wired to the device: profiles from the database, `--profile` into the glove and
speech, and voice commands acting on the real backend."""

from __future__ import annotations

import dataclasses
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from app import paths
from app.errors import BadInput
from app.reading.assemble import default_seams
from app.reading.backend import ReadingMode
from app.reading.clinician import StoredPin
from app.reading.presenter_backend import PresenterReadingBackend
from app.reading.store_profiles import StoreProfiles
from app.sessions.stimulator import QueuedAnswers
from app.tui.app import FingerEyeApp
from app.tui.screens.profiles import ProfilesScreen
from app.voice import commands as vc
from app.voice.control import NO_MICROPHONE, VoiceControl, act_on
from app.voice.listener import VoiceListener
from app.voice.process import ProcessRecognizer
from drivers.audio_in import ArraySource, NullSource, quiet_room
from drivers.glove.client import GloveClient
from drivers.speech.base import RecordingSpeech
from profiles.model import Profile
from profiles.store import ProfileStore, Role
from tests.conftest import DATA
from tests.fakes.tui_fakes import run_async, settle, until
from tests.functional.test_tui_real_backend import PULSE_S, SETTINGS, Glove, Rig, page
from tests.unit.drivers.glove.trace_checks import last_activity_s
from tests.unit.voice.conftest import read_wav

COMMANDS = DATA / "speech" / "commands"


def make_store(db: Path) -> None:
    with ProfileStore.open(db) as store:
        store.create(
            Profile(
                "Ana",
                output_mode="both",
                reading_speed_wpm=90,
                speech_rate_wpm=220,
                speech_volume=0.8,
                intensity_ma=1.5,
                comfort_max_ma=2.5,
                max_intensity_ma=3.0,
                phase_width_us=150,
                pulse_rate_hz=200.0,
                max_session_minutes=20,
            ),
            role=Role.CLINICIAN,
        )
        store.create(Profile("Ben", output_mode="audio", reading_speed_wpm=120))


@pytest.fixture
def db(tmp_path: Path) -> Path:
    path = tmp_path / "fingereye.sqlite3"
    make_store(path)
    return path


def test_store_profiles_list_get_and_keep_ceilings_for_the_clinician(db: Path) -> None:
    source = StoreProfiles(db)
    try:
        assert source.names() == ["Ana", "Ben"]
        assert source.default_name() == "Ana"  # the first profile created is the active one
        ana = source.get("Ana")
        assert (ana.output_mode, ana.reading_speed_wpm, ana.max_intensity_ma) == (
            ReadingMode.BOTH,
            90,
            3.0,
        )
        assert (ana.limit_ma, ana.phase_width_us, ana.pulse_rate_hz) == (2.5, 150, 200.0)
        with pytest.raises(BadInput, match="no profile named 'Zoe'"):
            source.get("Zoe")
        # A user's save of a ceiling is refused, and leaves nothing behind.
        with pytest.raises(BadInput, match="clinician ceiling"):
            source.save(ana.replace(max_intensity_ma=5.0))
        assert source.get("Ana").max_intensity_ma == 3.0
        source.save(ana.replace(intensity_ma=2.0))
        source.save(ana.replace(max_intensity_ma=2.5, intensity_ma=2.0), clinician=True)
        source.select("Ben")
    finally:
        source.close()
    with ProfileStore.open(db) as store:
        assert store.get("Ana").intensity_ma == 2.0
        assert store.get("Ana").max_intensity_ma == 2.5
        assert store.active_name() == "Ben"
        roles = [c.role for c in store.history("Ana") if c.setting == "max_intensity_ma"]
        assert roles == ["clinician"]


@pytest.fixture
def home_db() -> Iterator[Path]:
    path = paths.database_path()  # under the test's own FINGEREYE_HOME
    make_store(path)
    yield path


def test_profile_option_loads_presenter_speech_and_glove(home_db: Path) -> None:
    seams = default_seams(speech_enabled=False, profile_name="Ana", voice=False)
    try:
        backend = seams.backend
        assert isinstance(backend, PresenterReadingBackend)
        st = backend.state()
        assert (st.profile, st.mode, st.speed_wpm, st.intensity_ma, st.limit_ma) == (
            "Ana",
            ReadingMode.BOTH,
            90,
            1.5,
            2.5,
        )
        driver = backend.driver
        assert isinstance(driver, GloveClient)  # the glove service's, as every front end
        s = driver.settings  # what the service applied within Ana's limits
        assert (s.profile_intensity_ma, s.clinician_ceiling_ma) == (2.5, 3.0)
        assert (s.phase_width_us, s.pulse_rate_hz) == (150, 200)
        presenter = backend.presenter.settings
        assert (presenter.speech_rate_wpm, presenter.speech_volume) == (220, 0.8)
        assert presenter.mode == "both" and presenter.reading_speed_wpm == 90
        assert isinstance(seams.pin_check, StoredPin)
    finally:
        seams.close()


def test_unknown_profile_is_bad_input_before_the_glove_opens(home_db: Path) -> None:
    with pytest.raises(BadInput, match="no profile named 'Zoe'"):
        default_seams(speech_enabled=False, profile_name="Zoe", voice=False)


SIZE = (100, 40)


@run_async
async def test_profiles_screen_selects_from_the_database(db: Path, tmp_path: Path) -> None:
    glove = Glove()
    speech = RecordingSpeech()
    profiles = StoreProfiles(db)
    backend = PresenterReadingBackend(page, glove.braille, speech, driver=glove.driver)
    app = FingerEyeApp(backend, profiles, StoredPin(db), speech)
    try:
        async with app.run_test(size=SIZE) as pilot:
            await settle(app, pilot)
            assert backend.state().profile == "Ana"
            await pilot.press("f3")
            await until(lambda: isinstance(app.screen, ProfilesScreen), pilot)
            await settle(app, pilot)
            await pilot.press("tab")  # from Ana to Ben
            await pilot.press("enter")
            await until(lambda: backend.state().profile == "Ben", pilot)
            assert backend.state().mode is ReadingMode.AUDIO
            assert glove.driver.settings.clinician_ceiling_ma == 4.0  # Ben's default ceiling
            await pilot.press("ctrl+q")
    finally:
        backend.close()
        glove.braille.close()
        profiles.close()
    with ProfileStore.open(db) as store:
        assert store.active_name() == "Ben"  # the next start reads with Ben


def test_voice_actions_do_what_their_keys_do(tmp_path: Path) -> None:
    rig = Rig(tmp_path, SETTINGS)
    try:
        b = rig.backend
        assert act_on(b, vc.IntensityStep(1)) and b.state().intensity_ma == 1.5
        assert act_on(b, vc.IntensityLevel(10)) and b.state().intensity_ma == 3.0
        assert act_on(b, vc.IntensityStep(1)) and b.state().intensity_ma == 3.0  # the ceiling
        assert act_on(b, vc.SpeedStep(1)) and b.state().speed_wpm == 130
        assert act_on(b, vc.SetOutputMode("both")) and b.state().mode is ReadingMode.BOTH
        assert act_on(b, vc.Resume()) and b.state().playing
        rig.wait_for(lambda: len(rig.words_presented()) >= 1)
        assert act_on(b, vc.Pause()) and not b.state().playing
        assert not act_on(b, vc.Answer(True))  # no question waits for yes or no here
        assert act_on(b, vc.EmergencyStop()) and not b.state().stimulation_on
    finally:
        rig.close()
    kinds = rig.rows("SELECT kind, code FROM session_events WHERE kind = 'emergency_stop'")
    assert kinds and kinds[0][1] == "voice"


def test_no_microphone_is_said_once_and_push_to_talk_says_it_again(tmp_path: Path) -> None:
    rig = Rig(tmp_path, SETTINGS)
    told: list[str] = []
    voice = VoiceControl(rig.backend, rig.speech, source=NullSource())
    try:
        voice.start(told.append)
        assert voice.wait_ready(5.0)
        assert told == [NO_MICROPHONE]
        assert voice.push_to_talk() == NO_MICROPHONE
    finally:
        voice.close()
        rig.close()


def test_spoken_stop_zeroes_the_glove_without_the_key(tmp_path: Path) -> None:
    five = read_wav(COMMANDS / "five" / "audio_05-08-23-27-46-575qw_raep5.wav")
    stop = read_wav(COMMANDS / "stop" / "audio_05-08-23-41-20-3551ofqj54a.wav")
    gap = np.zeros(8000, np.int16)
    recognizer = ProcessRecognizer()  # as the app has it: decoding in a process of its own
    rig = Rig(tmp_path, SETTINGS)
    rig.backend.start()
    rig.wait_for(lambda: len(rig.words_presented()) >= 1)
    stopped = threading.Event()
    rig.backend.subscribe(lambda e: stopped.set() if not e.state.stimulation_on else None)
    source = ArraySource(np.concatenate([gap, five, gap, stop, gap]), realtime=True)
    voice = VoiceControl(rig.backend, rig.speech, source=source, recognizer=recognizer)
    try:
        voice.start(lambda _text: None)
        assert stopped.wait(30.0), "the spoken stop was not acted on"
        assert rig.glove.driver.fault is not None
        assert type(rig.glove.driver.fault).__name__ == "EmergencyStop"  # not a watchdog trip
        at = time.monotonic()
        time.sleep(0.3)
        assert last_activity_s(rig.glove.sim, at + PULSE_S, time.monotonic()) is None
        assert rig.backend.state().intensity_ma == 1.0  # "five" without the key: ignored
        assert voice.listener is not None
        assert [h.action for h in voice.listener.heard] == [vc.EmergencyStop()]
        assert [h.action for h in voice.listener.ignored] == [vc.IntensityLevel(5)]
        assert "Stimulation off." in [u.text for u in rig.speech.utterances]
    finally:
        voice.close()
        rig.close()


def test_push_to_talk_holds_reading_aloud_until_the_command_then_reads_on(
    tmp_path: Path,
) -> None:
    five = read_wav(COMMANDS / "five" / "audio_05-08-23-27-46-575qw_raep5.wav")
    rig = Rig(tmp_path, dataclasses.replace(SETTINGS, mode=ReadingMode.BOTH))
    rig.backend.start()
    rig.wait_for(lambda: len(rig.words_presented()) >= 1)
    source = ArraySource(np.concatenate([quiet_room(2.5), five, quiet_room(2.0)]), realtime=True)
    voice = VoiceControl(rig.backend, rig.speech, source=source, recognizer=ProcessRecognizer())
    try:
        voice.start(lambda _text: None)
        assert voice.wait_ready(10.0)
        assert voice.push_to_talk() is None  # before "five" is said
        assert not rig.backend.state().playing  # reading aloud holds while the user speaks
        held_at = len(rig.words_presented())
        rig.wait_for(lambda: rig.backend.state().intensity_ma == 1.5, timeout_s=30.0)
        rig.wait_for(lambda: rig.backend.state().playing, timeout_s=5.0)  # and reads on
        rig.wait_for(lambda: len(rig.words_presented()) > held_at, timeout_s=10.0)
        assert "Level 5." in [u.text for u in rig.speech.utterances]
    finally:
        voice.close()
        rig.close()


def test_push_to_talk_with_nothing_said_reads_on_when_the_window_closes(tmp_path: Path) -> None:
    rig = Rig(tmp_path, dataclasses.replace(SETTINGS, mode=ReadingMode.AUDIO))
    rig.backend.start()
    rig.wait_for(lambda: len(rig.words_presented()) >= 1)
    voice = VoiceControl(
        rig.backend,
        rig.speech,
        source=ArraySource(quiet_room(6.0), realtime=True),
        recognizer=ProcessRecognizer(),
        listener_factory=lambda *a, **k: VoiceListener(*a, window_s=0.5, **k),
    )
    try:
        voice.start(lambda _text: None)
        assert voice.wait_ready(10.0)
        voice.push_to_talk()
        assert not rig.backend.state().playing
        rig.wait_for(lambda: rig.backend.state().playing, timeout_s=5.0)
    finally:
        voice.close()
        rig.close()


def test_push_to_talk_in_braille_alone_does_not_pause(tmp_path: Path) -> None:
    rig = Rig(tmp_path, SETTINGS)  # braille: nothing talks over the user
    rig.backend.start()
    voice = VoiceControl(
        rig.backend, rig.speech, source=ArraySource(quiet_room(3.0)), recognizer=ProcessRecognizer()
    )
    try:
        voice.start(lambda _text: None)
        assert voice.wait_ready(10.0)
        voice.push_to_talk()
        assert rig.backend.state().playing
    finally:
        voice.close()
        rig.close()


def test_yes_and_no_are_listened_for_only_while_a_calibration_asks(tmp_path: Path) -> None:
    rig = Rig(tmp_path, SETTINGS)
    voice = VoiceControl(
        rig.backend, rig.speech, source=ArraySource(quiet_room(5.0)), recognizer=ProcessRecognizer()
    )
    try:
        voice.start(lambda _text: None)
        assert voice.wait_ready(10.0)
        listener = voice.listener
        assert listener is not None and not listener.answers_expected
        with rig.backend.calibrating(2.0, QueuedAnswers()):
            assert listener.answers_expected
        assert not listener.answers_expected
    finally:
        voice.close()
        rig.close()
