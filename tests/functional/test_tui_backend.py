"""The default reading backend the TUI drives: what reaches the glove and the speech, and when."""

from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Iterator

import pytest

from app.braille import BrailleTranslator
from app.presenter import Pacing
from app.reading.backend import (
    EventKind,
    ReadingBackend,
    ReadingEvent,
    ReadingMode,
    ReadingSettings,
)
from app.reading.clinician import InMemoryPin
from app.reading.presenter_backend import PresenterReadingBackend
from app.reading.profiles import InMemoryProfiles, ProfileRangeError, ProfileSource, TuiProfile
from drivers.braille_out.base import RecordingBraille
from drivers.speech.base import RecordingSpeech
from tests.fakes.tui_fakes import WORDS


class Running:
    def __init__(self, mode: ReadingMode = ReadingMode.BRAILLE, wpm: int = 300) -> None:
        self.braille, self.speech = RecordingBraille(), RecordingSpeech()
        self.backend = PresenterReadingBackend(
            lambda: list(WORDS),
            self.braille,
            self.speech,
            settings=ReadingSettings(mode, wpm, 2.0, 4.0, "test"),
        )
        self.events: list[ReadingEvent] = []
        self.backend.subscribe(self.events.append)
        self.stop = threading.Event()
        self.backend.load()
        self.thread = threading.Thread(target=self.backend.run, args=(self.stop,), daemon=True)
        self.thread.start()

    def wait_for(self, predicate, timeout_s: float = 5.0) -> None:  # type: ignore[no-untyped-def]
        deadline = time.monotonic() + timeout_s
        while not predicate():
            assert time.monotonic() < deadline, "condition not reached in time"
            time.sleep(0.01)

    def close(self) -> None:
        self.stop.set()
        self.thread.join(2.0)
        assert not self.thread.is_alive()


@pytest.fixture
def running() -> Iterator[Running]:
    r = Running()
    yield r
    r.close()


def test_the_fakes_cells_are_what_liblouis_gives() -> None:
    words = BrailleTranslator().translate("This is a lot").words
    assert [w.cells for w in words] == [w.cells for w in WORDS]


def test_seams_satisfy_their_protocols() -> None:
    r = Running()
    try:
        assert isinstance(r.backend, ReadingBackend)
        assert isinstance(InMemoryProfiles(), ProfileSource)
        assert InMemoryPin("123456").verify("123456").ok
    finally:
        r.close()


def test_reading_is_paced_and_ends_blank(running: Running) -> None:
    running.backend.start()
    running.wait_for(lambda: running.backend.state().tracking.value == "end of page")
    shown = [s for s in running.braille.shown if s.cells]
    assert [s.text for s in shown] == ["This", "is", "a", "lot"]
    # Paced by the presenter at 300 wpm: each word's cells, then the gap after it; "a" ends
    # line 1, so the pause before "lot" is the longer line gap.
    pacing = Pacing.for_wpm(300)
    for k, (a, b) in enumerate(itertools.pairwise(shown)):
        gap = pacing.line_gap_s if k == 2 else pacing.word_gap_s
        assert b.t_s - a.t_s >= (pacing.word_cells_s(len(a.cells)) + gap) * 0.9
    assert running.braille.shown[-1].cells == ()
    assert running.speech.texts == []  # braille mode says nothing


def test_emergency_stop_blanks_the_glove_before_it_returns(running: Running) -> None:
    running.backend.start()
    running.wait_for(lambda: any(s.cells for s in running.braille.shown))
    running.backend.emergency_stop()
    t_stop = time.monotonic()
    assert running.braille.shown[-1].cells == ()
    time.sleep(0.5)
    assert not [s for s in running.braille.shown if s.cells and s.t_s > t_stop]
    assert running.speech.stopped >= 1
    running.backend.start()  # reading again re-arms stimulation
    running.wait_for(lambda: any(s.cells and s.t_s > t_stop for s in running.braille.shown))


def test_pause_takes_the_cell_off_the_skin_and_next_presents_while_paused(
    running: Running,
) -> None:
    running.backend.start()
    running.wait_for(lambda: any(s.cells for s in running.braille.shown))
    running.backend.pause()
    running.wait_for(lambda: running.braille.shown[-1].cells == ())
    count = len(running.braille.shown)
    time.sleep(0.4)
    assert not [s for s in running.braille.shown[count:] if s.cells]  # paused means paused
    index = running.backend.state().word_index
    running.backend.next()
    running.wait_for(lambda: any(s.cells for s in running.braille.shown[count:]))
    assert running.braille.shown[count].text == WORDS[index + 1].text


def test_intensity_is_bounded_by_the_limit_and_zero() -> None:
    r = Running()
    try:
        for _ in range(10):
            r.backend.stronger()
        assert r.backend.state().intensity_ma == 4.0
        for _ in range(20):
            r.backend.weaker()
        assert r.backend.state().intensity_ma == 0.0
        r.backend.set_intensity(2.26)
        assert r.backend.state().intensity_ma == 2.5  # in 0.5 mA steps
        r.backend.apply(ReadingSettings(ReadingMode.BOTH, 100, 11.0, 12.0, "x"))
        st = r.backend.state()
        assert st.limit_ma == 10.0 and st.intensity_ma == 10.0  # never above the hardware max
        kinds = [e.kind for e in r.events]
        assert EventKind.LIMIT in kinds and EventKind.PROFILE in kinds
    finally:
        r.close()


def test_audio_mode_speaks_words_and_spell_spells() -> None:
    r = Running(ReadingMode.AUDIO)
    try:
        r.backend.spell()
        r.wait_for(lambda: r.speech.texts[:4] == ["T", "h", "i", "s"])  # letter by letter
        assert not [s for s in r.braille.shown if s.cells]
        r.backend.set_mode(ReadingMode.BOTH)
        r.backend.repeat()
        r.wait_for(lambda: any(s.cells == WORDS[0].cells for s in r.braille.shown))
        assert r.speech.texts[-1] == "This"
    finally:
        r.close()


def test_profile_ranges_are_checked_with_clear_messages() -> None:
    with pytest.raises(ProfileRangeError, match=r"intensity 7 mA is outside 0-6 \(the ceiling\)"):
        TuiProfile("a", intensity_ma=7.0)
    with pytest.raises(ProfileRangeError, match="maximum intensity 12 mA is outside 0-10"):
        TuiProfile("a", max_intensity_ma=12.0)
    assert TuiProfile("a", comfort_max_ma=3.0).limit_ma == 3.0


def test_pin_lockout_uses_the_clock() -> None:
    now = [0.0]
    pin = InMemoryPin("432109", max_attempts=2, lockout_s=30, clock=lambda: now[0])
    assert pin.verify("0000").message == "wrong PIN, 1 try left"
    assert pin.verify("0000").message == "wrong PIN, locked for 30 seconds"
    assert not pin.verify("432109").ok
    now[0] = 31.0
    assert pin.verify("432109").ok


def test_announcements_interrupt_each_other_but_news_waits_its_turn() -> None:
    from app.reading.announcer import Announcer
    from tests.fakes.tui_fakes import SlowSpeech

    speech = SlowSpeech(render_s=0.3)
    announcer = Announcer(speech)
    try:
        announcer.say("Reading screen")
        time.sleep(0.1)  # being rendered now
        announcer.say("page ready", interrupt=False)
        announcer.say("intensity 2.5 milliamps")
        announcer.say("intensity 3 milliamps")  # replaces 2.5 before it is spoken
        assert announcer.idle(5.0)
        assert speech.texts == ["Reading screen", "intensity 3 milliamps", "page ready"]
        assert speech.stopped == 3  # every answer cuts off what is playing; news never does
        announcer.enabled = False
        announcer.say("nobody hears this")
        assert announcer.idle(1.0) and speech.texts[-1] == "page ready"
    finally:
        announcer.close()


def test_every_event_kind_but_words_has_something_to_say() -> None:
    from app.reading.backend import ReadingState, Tracking
    from app.reading.phrases import event_phrase

    st = ReadingState(tracking=Tracking.LOST, word_count=3, intensity_ma=4.5)
    # The word itself is presented; STATUS only redraws (the current measured each second).
    silent = {EventKind.WORD, EventKind.SPELL, EventKind.STATUS}
    for kind in EventKind:
        phrase = event_phrase(ReadingEvent(kind, st, "detail"))
        assert (phrase is None) == (kind in silent), kind
    assert event_phrase(ReadingEvent(EventKind.TRACKING, st)) == "lost the line"
    assert event_phrase(ReadingEvent(EventKind.INTENSITY, st)) == "intensity 4.5 milliamps"


@pytest.mark.parametrize("short", ["1234", "12345", "12a456", ""])
def test_a_clinician_pin_is_at_least_six_digits_in_memory_too(short: str) -> None:
    with pytest.raises(ValueError, match="6 to 12 digits"):
        InMemoryPin(short)
