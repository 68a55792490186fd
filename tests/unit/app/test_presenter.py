"""The presenter, judged by what the reader would feel (recorded cells and when) and hear."""

from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Callable

import pytest

from app.braille import BrailleTranslator
from app.presenter import (
    BadMode,
    BadSpeed,
    LineEnded,
    ModeChanged,
    Pacing,
    PageEnded,
    PageWord,
    Paused,
    Presenter,
    PresenterEvent,
    PresenterSettings,
    TrackingLost,
    WordPresented,
    WordSpelled,
    words_from_text,
)
from drivers.braille_out.base import RecordingBraille, ShownCells
from drivers.speech.base import RecordingSpeech

PAGE = "The cat sat on the mat\nand 12 dogs ran home\nthe end"
PAGE_WORDS = PAGE.split()
FAST_WPM = 300  # fast enough for quick tests, slow enough to time cells on a loaded machine


class Events:
    def __init__(self) -> None:
        self.items: list[PresenterEvent] = []
        self.hooks: list[Callable[[PresenterEvent], None]] = []
        self.lock = threading.Lock()

    def __call__(self, event: PresenterEvent) -> None:
        with self.lock:
            self.items.append(event)
        for hook in self.hooks:
            hook(event)

    def of(self, kind: type) -> list:  # type: ignore[type-arg]
        with self.lock:
            return [e for e in self.items if isinstance(e, kind)]

    def words(self) -> list[str]:
        return [e.text for e in self.of(WordPresented)]


def make(
    mode: str = "braille",
    wpm: int = FAST_WPM,
    cells_at_once: int | None = 1,
    seconds_per_word: float = 0.0,
) -> tuple[Presenter, RecordingBraille, RecordingSpeech, Events]:
    braille = RecordingBraille(cells_at_once=cells_at_once)
    speech = RecordingSpeech(seconds_per_word=seconds_per_word)
    presenter = Presenter(
        braille,
        speech,
        BrailleTranslator(2, "ueb"),
        PresenterSettings(mode=mode, reading_speed_wpm=wpm),
    )
    events = Events()
    presenter.add_listener(events)
    return presenter, braille, speech, events


def felt_cells(shown: list[ShownCells]) -> list[int]:
    """The non-blank cells the reader felt, in order."""
    return [s.cells[0] for s in shown if s.cells]


def test_glove_gets_every_cell_of_the_page_one_at_a_time_in_context() -> None:
    presenter, braille, speech, events = make()
    with presenter:
        presenter.load_text(PAGE)
        assert presenter.wait_until_idle(20)
    expected = []
    translator = BrailleTranslator(2, "ueb")
    for line in PAGE.splitlines():
        for w in translator.translate(line).words:
            expected.extend(w.cells)
    assert felt_cells(braille.shown) == expected
    assert all(len(s.cells) <= 1 for s in braille.shown)
    assert 0x3C in felt_cells(braille.shown)  # the numeric indicator of "12", sliced in context
    assert events.words() == PAGE_WORDS
    assert speech.texts == []  # braille mode says nothing
    assert [e.line for e in events.of(LineEnded)] == [1, 2, 3]
    assert len(events.of(PageEnded)) == 1
    assert braille.shown[-1].cells == ()  # left blank


def test_cell_timing_follows_the_reading_speed_with_longer_word_and_line_pauses() -> None:
    wpm = 120
    pacing = Pacing.for_wpm(wpm)
    presenter, braille, _speech, _events = make(wpm=wpm)
    with presenter:
        presenter.load_text("cat dog\nfix")  # no contractions: nine cells
        assert presenter.wait_until_idle(20)
    shown = braille.shown
    on_s = [b.t_s - a.t_s for a, b in itertools.pairwise(shown) if a.cells]
    blank_s = [b.t_s - a.t_s for a, b in itertools.pairwise(shown) if not a.cells]
    assert len(on_s) == 9  # c a t d o g f i x
    for d in on_s:
        assert d == pytest.approx(pacing.cell_on_s, abs=0.02)
    # blanks: 2 cell gaps, word gap, 2 cell gaps, line gap, 2 cell gaps, then the page end
    assert len(blank_s) >= 8
    cell_gaps = [blank_s[i] for i in (0, 1, 3, 4, 6, 7)]
    word_gap, line_gap = blank_s[2], blank_s[5]
    assert max(cell_gaps) < word_gap < line_gap
    assert word_gap == pytest.approx(pacing.word_gap_s, abs=0.02)
    assert line_gap == pytest.approx(pacing.line_gap_s, abs=0.02)


def test_faster_reading_speed_presents_the_same_cells_in_less_time() -> None:
    def duration(wpm: int) -> float:
        presenter, braille, _s, _e = make(wpm=wpm)
        with presenter:
            presenter.load_text("the quick brown fox")
            assert presenter.wait_until_idle(20)
        return braille.shown[-1].t_s - braille.shown[0].t_s

    slow, fast = duration(150), duration(300)
    assert fast < slow * 0.7


def test_a_display_gets_whole_words_cut_to_its_width() -> None:
    presenter, braille, _speech, events = make(cells_at_once=None)
    braille.cell_count = 3
    with presenter:
        presenter.load_text("cat extraordinary")
        assert presenter.wait_until_idle(20)
    shown = [s for s in braille.shown if s.cells]
    assert shown[0].cells == (9, 1, 30) and shown[0].text == "cat"
    extraordinary = BrailleTranslator().translate("extraordinary").cells
    pieces = [s.cells for s in shown[1:]]
    assert all(len(p) <= 3 for p in pieces)
    assert sum(pieces, ()) == extraordinary
    assert events.words() == ["cat", "extraordinary"]


def test_audio_mode_speaks_each_word_once_in_order_and_sends_no_cells() -> None:
    presenter, braille, speech, _events = make(mode="audio")
    with presenter:
        presenter.load_text(PAGE)
        assert presenter.wait_until_idle(20)
    assert speech.texts == PAGE_WORDS
    assert felt_cells(braille.shown) == []
    assert [name for _t, name in speech.earcons].count("line_end") == 3
    assert speech.earcons[-1][1] == "page_end"


def test_audio_mode_waits_for_each_word_to_be_spoken() -> None:
    presenter, _braille, speech, _events = make(mode="audio", seconds_per_word=0.15)
    with presenter:
        presenter.load_text("one two three")
        assert presenter.wait_until_idle(20)
    starts = [u.t_s for u in speech.utterances]
    gaps = [b - a for a, b in itertools.pairwise(starts)]
    assert all(g >= 0.15 for g in gaps)


def test_both_mode_speaks_each_word_while_its_cells_are_shown() -> None:
    presenter, braille, speech, _events = make(mode="both", wpm=120)
    with presenter:
        presenter.load_text("cat dog fix")
        assert presenter.wait_until_idle(20)
    assert speech.texts == ["cat", "dog", "fix"]
    assert felt_cells(braille.shown) == [9, 1, 30, 25, 21, 27, 11, 10, 45]
    for utterance in speech.utterances:
        word_cells = [s for s in braille.shown if s.text == utterance.text and s.cells]
        # speech starts during the word's first cell, so the two stay in step
        assert word_cells[0].t_s <= utterance.t_s <= word_cells[1].t_s


def _switch_after(events: Events, presenter: Presenter, index: int, mode: str) -> None:
    def hook(event: PresenterEvent) -> None:
        if isinstance(event, WordPresented) and event.index == index:
            presenter.set_mode(mode)

    events.hooks.append(hook)


@pytest.mark.parametrize(("first", "second"), [("braille", "audio"), ("audio", "braille")])
def test_mode_switch_halfway_neither_repeats_nor_skips_a_word(first: str, second: str) -> None:
    presenter, braille, speech, events = make(mode=first)
    half = len(PAGE_WORDS) // 2
    _switch_after(events, presenter, half, second)
    with presenter:
        presenter.load_text(PAGE)
        assert presenter.wait_until_idle(20)
    presented = events.of(WordPresented)
    assert [e.index for e in presented] == list(range(len(PAGE_WORDS)))
    assert [e.text for e in presented] == PAGE_WORDS
    modes = [e.mode for e in presented]
    # the word being presented when the switch came is finished in the old mode
    assert modes == [first] * (half + 1) + [second] * (len(PAGE_WORDS) - half - 1)
    spoken = PAGE_WORDS[half + 1 :] if second == "audio" else PAGE_WORDS[: half + 1]
    assert speech.texts == spoken
    assert events.of(ModeChanged)[0].mode == second
    # what the reader got across both outputs is the page, once
    braille_words = []
    for s in braille.shown:
        if s.cells and (not braille_words or braille_words[-1] != s.text):
            braille_words.append(s.text)
    braille_part = PAGE_WORDS[: half + 1] if first == "braille" else PAGE_WORDS[half + 1 :]
    assert braille_words == braille_part


def test_pause_stops_output_and_resume_gives_the_interrupted_word_again() -> None:
    presenter, braille, _speech, events = make(wpm=60)
    hit = threading.Event()

    def hook(event: PresenterEvent) -> None:
        if isinstance(event, WordPresented) and event.index == 1 and not hit.is_set():
            hit.set()

    events.hooks.append(hook)
    with presenter:
        presenter.load_text("alpha bravo charlie")
        assert hit.wait(10)
        time.sleep(0.05)
        presenter.pause()
        assert presenter.wait_until_idle(5)
        assert presenter.paused
        count = len(braille.shown)
        time.sleep(0.4)
        assert len(braille.shown) == count  # nothing while paused
        assert braille.shown[-1].cells == ()
        presenter.resume()
        assert presenter.wait_until_idle(20)
    presented = events.of(WordPresented)
    assert [e.text for e in presented] == ["alpha", "bravo", "bravo", "charlie"]
    assert presented[2].repeated
    assert [p.paused for p in events.of(Paused)] == [True, False]


def test_repeat_previous_next_and_next_line() -> None:
    presenter, _braille, _speech, events = make(mode="audio")
    with presenter:
        presenter.load_text(PAGE, play=False)
        assert presenter.wait_until_idle(5)
        presenter.next_word()  # while paused: present one word, stay paused
        assert presenter.wait_until_idle(5)
        presenter.next_word()
        assert presenter.wait_until_idle(5)
        presenter.repeat_word()
        assert presenter.wait_until_idle(5)
        presenter.previous_word()
        assert presenter.wait_until_idle(5)
        presenter.next_line()
        assert presenter.wait_until_idle(5)
        assert presenter.paused
    texts = events.words()
    assert texts == ["The", "cat", "cat", "The", "and"]
    repeated = [e.repeated for e in events.of(WordPresented)]
    assert repeated == [False, False, True, True, False]


def test_spell_word_speaks_letters_and_gives_their_cells_one_by_one() -> None:
    presenter, braille, speech, events = make(mode="both")
    with presenter:
        presenter.load_text("The cat", play=False)
        assert presenter.wait_until_idle(5)
        presenter.next_word()
        assert presenter.wait_until_idle(5)
        presenter.spell_word()
        assert presenter.wait_until_idle(10)
    assert speech.texts == ["The", "T", "h", "e"]
    spelled = [s for s in braille.shown if s.cells and s.text in ("T", "h", "e")]
    # T is capital sign + t (grade 1, letter by letter: no 'the' contraction)
    assert [(s.text, s.cells[0]) for s in spelled] == [
        ("T", 0x20),
        ("T", 0x1E),
        ("h", 0x13),
        ("e", 0x11),
    ]
    assert [e.text for e in events.of(WordSpelled)] == ["The"]
    assert presenter.position == 1  # reading goes on after the spelled word


def test_set_speed_live_changes_cell_durations() -> None:
    presenter, braille, _speech, events = make(wpm=100)

    def hook(event: PresenterEvent) -> None:
        if isinstance(event, WordPresented) and event.index == 1:
            presenter.set_speed(400)

    events.hooks.append(hook)
    with presenter:
        presenter.load_text("cat dog hen")
        assert presenter.wait_until_idle(20)
    assert presenter.reading_speed_wpm == 400
    shown = braille.shown
    on_s = [b.t_s - a.t_s for a, b in itertools.pairwise(shown) if a.cells]
    assert on_s[0] == pytest.approx(Pacing.for_wpm(100).cell_on_s, abs=0.02)
    assert on_s[-1] == pytest.approx(Pacing.for_wpm(400).cell_on_s, abs=0.02)
    assert events.words() == ["cat", "dog", "hen"]


def test_streamed_words_interrupt_the_old_one_and_tracking_lost_stops() -> None:
    presenter, braille, speech, events = make(mode="both", wpm=30)
    with presenter:
        presenter.word_entered("extraordinary", 4)
        time.sleep(0.1)
        presenter.word_entered("cat", 4)
        time.sleep(0.05)
        presenter.tracking_lost()
        assert presenter.wait_until_idle(5)
        time.sleep(0.3)
    assert events.words() == ["extraordinary", "cat"]
    assert speech.texts == ["extraordinary", "cat"]
    assert "tracking_lost" in [name for _t, name in speech.earcons]
    assert len(events.of(TrackingLost)) == 1
    cells = felt_cells(braille.shown)
    assert 9 in cells and len(cells) < len(BrailleTranslator().translate("extraordinary").cells) + 3
    assert braille.shown[-1].cells == ()


def test_first_cell_follows_a_streamed_word_quickly() -> None:
    presenter, braille, _speech, _events = make()
    with presenter:
        time.sleep(0.15)  # the presenter is idle, waiting
        t0 = time.monotonic()
        presenter.word_entered("cat", 1)
        deadline = time.monotonic() + 2
        while not braille.shown and time.monotonic() < deadline:
            time.sleep(0.001)
    assert braille.shown and braille.shown[0].t_s - t0 < 0.1


def test_a_broken_listener_does_not_stop_reading() -> None:
    presenter, _braille, speech, _events = make(mode="audio")

    def broken(_event: PresenterEvent) -> None:
        raise RuntimeError("listener bug")

    presenter.add_listener(broken)
    with presenter:
        presenter.load_text("one two")
        assert presenter.wait_until_idle(10)
    assert speech.texts == ["one", "two"]


def test_pre_translated_cells_are_kept_and_bad_settings_refused() -> None:
    presenter, braille, _speech, _events = make()
    with presenter:
        presenter.load_page([PageWord("x", 1, (0x3F,))])
        assert presenter.wait_until_idle(5)
    assert felt_cells(braille.shown) == [0x3F]
    with pytest.raises(BadMode):
        presenter.set_mode("smell")
    with pytest.raises(BadSpeed):
        presenter.set_speed(5000)
    with pytest.raises(BadMode):
        PresenterSettings(mode="loud")
    assert words_from_text("a b\n\nc")[-1] == PageWord("c", 3)


def test_commands_by_name() -> None:
    presenter, _b, _s, events = make(mode="audio")
    with presenter:
        presenter.load_text("one two three", play=False)
        presenter.command("next_word")
        assert presenter.wait_until_idle(5)
        presenter.command("repeat_word")
        assert presenter.wait_until_idle(5)
        with pytest.raises(ValueError):
            presenter.command("explode")
    assert events.words() == ["one", "one"]


def test_previous_line_and_display_keys_steer_reading() -> None:
    class KeyedDisplay(RecordingBraille):
        def __init__(self, keys: list[str]) -> None:
            super().__init__(cells_at_once=None)
            self.keys = keys

        def read_command(self, timeout_s: float = 0.0) -> str | None:
            if self.keys:
                return self.keys.pop(0)
            time.sleep(timeout_s)
            return None

    display = KeyedDisplay(["next_word", "next_word", "next_line", "previous_line"])
    presenter = Presenter(
        display, RecordingSpeech(), BrailleTranslator(), PresenterSettings(reading_speed_wpm=400)
    )
    events = Events()
    presenter.add_listener(events)
    presenter.load_text(PAGE, play=False)
    with presenter:
        deadline = time.monotonic() + 10
        while len(events.of(WordPresented)) < 4 and time.monotonic() < deadline:
            time.sleep(0.02)
        assert presenter.wait_until_idle(5)
    # each key presents one word while paused; the line keys jump to a line's first word
    assert events.words() == ["The", "cat", "and", "The"]


def test_settings_from_a_profile_mapping() -> None:
    settings = PresenterSettings.from_mapping(
        {"mode": "both", "reading_speed_wpm": 90, "code": "ebae", "intensity_ma": 2.0}
    )
    assert (settings.mode, settings.reading_speed_wpm, settings.code) == ("both", 90, "ebae")


def test_the_lcd_follows_word_mode_and_faults() -> None:
    from app.presenter.lcd_status import LcdStatusListener
    from drivers.lcd.hd44780 import Hd44780
    from drivers.lcd.simulator import LcdBackpackSimulator
    from drivers.lcd.status import StatusLcd

    sim = LcdBackpackSimulator()
    faults: list[str] = []
    listener = LcdStatusListener(
        StatusLcd(Hd44780(sim, sleep=lambda _s: None)),
        "braille",
        FAST_WPM,
        intensity_ma=lambda: 3.0,
        faults=lambda: faults,
    )
    presenter, _braille, _speech, events = make()
    presenter.add_listener(listener)
    events.hooks.append(
        lambda e: presenter.set_mode("both") if isinstance(e, WordPresented) else None
    )
    with presenter:
        presenter.load_text("hello world")
        assert presenter.wait_until_idle(10)
    assert sim.lines() == ["world           ", "B+A 300wpm 3.00m"]
    faults.append("overcurrent")
    listener.refresh()
    assert sim.lines()[1] == "FAULT overcurren"


def test_line_end_tone_waits_for_the_last_word_and_next_line_tone_comes_first() -> None:
    presenter, _braille, speech, events = make(mode="audio", seconds_per_word=0.12)
    with presenter:
        presenter.load_text("one two\nthree four\nfive", play=False)
        presenter.next_word()
        assert presenter.wait_until_idle(5)
        presenter.next_line()
        assert presenter.wait_until_idle(5)
        presenter.resume()
        assert presenter.wait_until_idle(10)
    said = {u.text: u for u in speech.utterances}
    tones = speech.earcons
    next_line = [t for t, name in tones if name == "next_line"]
    line_ends = [t for t, name in tones if name == "line_end"]
    assert len(next_line) == 1 and next_line[0] < said["three"].t_s
    # line 2 ends after "four" has been spoken in full, not on top of it
    assert any(t >= said["four"].t_s + 0.12 - 0.005 for t in line_ends)
    assert events.words() == ["one", "three", "four", "five"]


def test_pause_in_the_pause_after_a_word_does_not_repeat_it() -> None:
    presenter, braille, _speech, events = make(wpm=20)  # a 0.34 s cell, then a 0.86 s pause
    with presenter:
        presenter.load_text("a yo")  # "a" is one cell
        deadline = time.monotonic() + 5
        while len(braille.shown) < 2 and time.monotonic() < deadline:
            time.sleep(0.005)  # until the cell of "a" is over and its word pause began
        time.sleep(0.2)
        presenter.pause()
        assert presenter.wait_until_idle(5)
        presenter.set_speed(300)
        presenter.resume()
        assert presenter.wait_until_idle(10)
    assert events.words() == ["a", "yo"]
    assert [p.index for p in events.of(Paused)] == [1, 1]


def test_mode_switches_at_any_moment_never_repeat_or_skip_a_word() -> None:
    import random

    rng = random.Random(4)
    presenter, _braille, speech, events = make(mode="braille", seconds_per_word=0.02)
    text = " ".join(f"w{i}" for i in range(30))
    with presenter:
        presenter.load_text(text)
        for _ in range(12):
            time.sleep(rng.uniform(0.0, 0.12))  # mid-cell, mid-gap, mid-speech
            presenter.set_mode(rng.choice(["braille", "audio", "both"]))
        assert presenter.wait_until_idle(30)
    presented = events.of(WordPresented)
    assert [e.text for e in presented] == text.split()
    assert len(events.of(ModeChanged)) >= 3
    spoken = [e.text for e in presented if e.mode in ("audio", "both")]
    assert speech.texts == spoken


def test_read_page_runs_a_whole_page_or_stops_at_its_time_limit() -> None:
    from dataclasses import dataclass

    from app.presenter.runner import read_page

    @dataclass(frozen=True)
    class DemoLike:
        text: str
        cells: tuple[int, ...]
        line: int

    words = [DemoLike("cat", (9, 1, 30), 1), DemoLike("dog", (25, 21, 27), 1)]
    braille, speech = RecordingBraille(cells_at_once=1), RecordingSpeech()
    settings = PresenterSettings(mode="both", reading_speed_wpm=300)
    assert read_page(words, braille, speech, settings) == 2
    assert felt_cells(braille.shown) == [9, 1, 30, 25, 21, 27]
    assert speech.texts == ["cat", "dog"]
    many = [DemoLike("cat", (9, 1, 30), i) for i in range(100)]
    t0 = time.monotonic()
    n = read_page(many, RecordingBraille(), RecordingSpeech(), settings, seconds=0.5)
    assert time.monotonic() - t0 < 2.0 and 1 <= n < 100


def test_audio_mode_follows_the_reading_speed_when_speech_is_quicker() -> None:
    # Issue 15: at 10, 60 and 260 wpm words came every ~0.65 s (the speech's own pace).
    def gaps(wpm: int) -> list[float]:
        presenter, _braille, speech, _events = make(mode="audio", wpm=wpm, seconds_per_word=0.05)
        with presenter:
            presenter.load_text("one two three four")
            assert presenter.wait_until_idle(20)
        starts = [u.t_s for u in speech.utterances]
        return [b - a for a, b in itertools.pairwise(starts)]

    slow, fast = gaps(60), gaps(240)
    assert all(g >= 0.95 for g in slow)  # 60 wpm: a word a second
    assert all(0.2 <= g < 0.95 for g in fast)  # 240 wpm: a quarter of a second, not a second
    assert sum(fast) < sum(slow) / 2
