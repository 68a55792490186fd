"""The presenter: decides what the reader feels and hears, and when.

It runs in its own thread. Words arrive as a page (or a file) or one at a time from the
fingertip-camera follower; commands (pause, repeat, spell, next line, mode, speed...) arrive from
any thread through a queue and take effect within one queue wake-up, interrupting the word
being presented where they should. Every wait is a queue wait with a timeout.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from app.braille import BrailleTranslator
from app.presenter.events import (
    MODES,
    LineEnded,
    ModeChanged,
    PageEnded,
    Paused,
    PresenterEvent,
    SpeedChanged,
    TrackingLost,
    WordPresented,
    WordSpelled,
)
from app.presenter.pacing import Pacing
from app.presenter.words import PageWord, ReadyWord, prepare_words, words_from_text
from drivers.braille_out.base import BrailleOutput
from drivers.cells import Cell
from drivers.speech.base import SpeechOutput

log = logging.getLogger(__name__)

IDLE_POLL_S = 0.1
KEY_POLL_S = 0.1
AUDIO_WORD_GAP_S = 0.06  # silence between spoken words in audio mode
AUDIO_LINE_GAP_S = 0.3

#: The follower's cues as the reader perceives them: an earcon in the modes that have sound
#: (FingerReader- and HandSight-style guidance between words). The next-line tone is played by
#: the presenter itself when words change line; "lost" is :meth:`Presenter.tracking_lost`.
CUE_EARCONS: dict[str, str] = {
    "line_end": "line_end",
    "drift_above": "drift_above",
    "drift_below": "drift_below",
    "recovered": "tracking_recovered",
}
#: Cues after which the glove must not keep a word under the finger.
CUE_BLANKS_GLOVE = frozenset({"line_end", "lost"})


class BadMode(ValueError):
    """A reading mode that is not braille, audio or both."""


@dataclass(frozen=True)
class PresenterSettings:
    """What the presenter takes from the user's profile."""

    mode: str = "braille"
    reading_speed_wpm: int = 60
    grade: int = 2
    code: str = "ueb"
    speech_rate_wpm: int = 175
    speech_volume: float = 1.0
    speech_voice: str | None = None
    language: str = "en"  # the reader's language: its braille tables (profiles/languages.py)

    @classmethod
    def from_mapping(cls, values: dict[str, Any]) -> PresenterSettings:
        """Settings from a profile's mapping; keys the presenter does not use are ignored."""
        known = {f for f in cls.__dataclass_fields__}
        return cls(**{k: v for k, v in values.items() if k in known and v is not None})

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise BadMode(f"reading mode {self.mode!r} is not one of {', '.join(MODES)}")
        Pacing.for_wpm(self.reading_speed_wpm)  # raises BadSpeed


class _Interrupted(Exception):
    """Raised inside a word's presentation when a command cuts it short."""


Listener = Callable[[PresenterEvent], None]


class Presenter:
    """Presents words by mode (braille, audio, both) at the reading speed.

    Args:
        braille: the active braille output (its ``cells_at_once`` decides cell-by-cell or whole
            words).
        speech: the speech output.
        translator: the liblouis wrapper; by default one for ``settings``' grade and code.
        settings: mode, reading speed, grade/code and speech settings.
    """

    def __init__(
        self,
        braille: BrailleOutput,
        speech: SpeechOutput,
        translator: BrailleTranslator | None = None,
        settings: PresenterSettings | None = None,
    ) -> None:
        self.settings = settings or PresenterSettings()
        self.braille = braille
        self.speech = speech
        self.translator = translator or BrailleTranslator(
            self.settings.grade, self.settings.code, self.settings.language
        )
        self.pacing = Pacing.for_wpm(self.settings.reading_speed_wpm)
        self.speech.configure(
            self.settings.speech_rate_wpm, self.settings.speech_volume, self.settings.speech_voice
        )
        self._mode = self.settings.mode
        self._words: list[ReadyWord] = []
        self._index = 0  # the next word to present
        self._current: int | None = None  # the word presented last (or now)
        self._paused = False
        self._single = False  # present one word, then pause again (a command while paused)
        self._repeated = False
        self._spell: int | None = None
        self._earcon: str | None = None  # to play before the next word
        self._word_given = False  # the current word's cells and speech are all out
        self._streaming = False
        self._closing = False
        self._presenting = False
        self._commands: queue.Queue[tuple[str, Any]] = queue.Queue()
        self._listeners: list[Listener] = []
        self._idle = threading.Event()
        self._thread: threading.Thread | None = None
        self._keys: threading.Thread | None = None

    # -- life cycle -------------------------------------------------------------------------

    def start(self) -> Presenter:
        if self._thread is None:
            self._closing = False
            self._thread = threading.Thread(target=self._run, name="presenter", daemon=True)
            self._thread.start()
        # A display with its own keys (BrlAPI panning keys) steers reading too.
        if self._keys is None and type(self.braille).read_command is not BrailleOutput.read_command:
            self._keys = threading.Thread(target=self._read_keys, name="braille-keys", daemon=True)
            self._keys.start()
        return self

    def _read_keys(self) -> None:
        while not self._closing:
            try:
                name = self.braille.read_command(timeout_s=KEY_POLL_S)
            except Exception:  # a display that went away: stop reading its keys, keep reading
                log.exception("reading the braille display's keys failed")
                return
            if name is None or self._closing:
                continue
            try:
                self.command(name)
            except ValueError:  # a key this presenter has no command for
                log.warning("braille display sent an unknown command %r", name)

    def close(self, timeout_s: float = 2.0) -> None:
        """Stop presenting, blank the braille output and silence speech."""
        self._send("close")
        if self._thread is None:
            self._closing = True
        if self._thread is not None:
            self._thread.join(timeout_s)
            if self._thread.is_alive():
                log.error("presenter thread did not stop within %.1f s", timeout_s)
        self._thread = None
        if self._keys is not None:
            self._keys.join(timeout_s)
            self._keys = None
        self.speech.stop()
        self.braille.clear()

    def __enter__(self) -> Presenter:
        return self.start()

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def add_listener(self, listener: Listener) -> None:
        self._listeners.append(listener)

    def remove_listener(self, listener: Listener) -> None:
        if listener in self._listeners:
            self._listeners.remove(listener)

    # -- input and commands (any thread) ------------------------------------------------------

    def load_page(self, words: Sequence[PageWord], start_index: int = 0, play: bool = True) -> None:
        """Read a page of words (with line numbers), translated line by line in context."""
        self._send("load", (prepare_words(words, self.translator), start_index, play))

    def load_text(self, text: str, play: bool = True) -> None:
        self.load_page(words_from_text(text), play=play)

    def word_entered(self, text: str, line: int, cells: Sequence[Cell] | None = None) -> None:
        """The follower's finger entered a word: present it now, interrupting the old one."""
        ready = cells if cells is not None else self.translator.translate(text).cells
        self._send("enter", ReadyWord(text, line, tuple(ready)))

    def tracking_lost(self) -> None:
        self._send("lost")

    def cue(self, kind: str) -> None:
        """A cue from the fingertip follower (line end, drift, lost, recovered), by the mode.

        Cues this presenter has no output for (next line, line jump, back on the line) are
        carried by the words that follow them.
        """
        if kind == "lost":
            self.tracking_lost()
        elif kind in CUE_EARCONS:
            self._send("cue", kind)

    def pause(self) -> None:
        self._send("pause")

    def resume(self) -> None:
        self._send("resume")

    def toggle_pause(self) -> None:
        self._send("toggle")

    def repeat_word(self) -> None:
        self._send("repeat")

    def spell_word(self) -> None:
        self._send("spell")

    def previous_word(self) -> None:
        self._send("previous")

    def next_word(self) -> None:
        self._send("next")

    def next_line(self) -> None:
        self._send("next_line")

    def previous_line(self) -> None:
        self._send("previous_line")

    def set_mode(self, mode: str) -> None:
        """Switch mode from the next word on: the reading position is kept."""
        if mode not in MODES:
            raise BadMode(f"reading mode {mode!r} is not one of {', '.join(MODES)}")
        self._send("mode", mode)

    def set_speed(self, reading_speed_wpm: int) -> None:
        self._send("speed", Pacing.for_wpm(reading_speed_wpm))

    def set_speech(
        self, rate_wpm: int | None = None, volume: float | None = None, voice: str | None = None
    ) -> None:
        self._send("speech", (rate_wpm, volume, voice))

    COMMANDS = (
        "pause",
        "resume",
        "toggle",
        "repeat",
        "spell",
        "previous",
        "next",
        "next_line",
        "previous_line",
    )

    def command(self, name: str) -> None:
        """A command by name (keys, voice, a display's panning keys)."""
        aliases = {"repeat_word": "repeat", "spell_word": "spell", "previous_word": "previous"}
        aliases |= {"next_word": "next", "toggle_pause": "toggle", "stop": "pause"}
        name = aliases.get(name, name)
        if name not in self.COMMANDS:
            raise ValueError(f"no presenter command {name!r}")
        self._send(name)

    def wait_until_idle(self, timeout_s: float = 10.0) -> bool:
        """Wait until nothing is being presented (page read, or paused) and no command waits."""
        deadline = time.monotonic() + timeout_s
        while self._idle.wait(max(0.0, deadline - time.monotonic())):
            if self._commands.empty():
                return True
            self._idle.clear()
        return False

    # -- state ---------------------------------------------------------------------------------

    @property
    def mode(self) -> str:
        return self._mode

    @property
    def reading_speed_wpm(self) -> int:
        return self.pacing.reading_speed_wpm

    @property
    def paused(self) -> bool:
        return self._paused

    @property
    def position(self) -> int:
        """Index of the next word to be presented."""
        return self._index

    @property
    def words(self) -> list[ReadyWord]:
        return list(self._words)

    # -- the presenter thread ---------------------------------------------------------------

    def _send(self, name: str, arg: Any = None) -> None:
        self._idle.clear()
        self._commands.put((name, arg))

    def _emit(self, event: PresenterEvent) -> None:
        for listener in list(self._listeners):
            try:
                listener(event)
            except Exception:  # a broken listener must not stop the reading
                log.exception("presenter listener failed on %s", type(event).__name__)

    def _run(self) -> None:
        while not self._closing:
            if self._spell is not None:
                self._do_spell(self._spell)
                continue
            if self._paused or self._index >= len(self._words):
                try:
                    item = self._commands.get(timeout=IDLE_POLL_S)
                except queue.Empty:
                    if self._commands.empty():
                        self._idle.set()
                    continue
                self._handle(*item)
                continue
            index = self._index
            try:
                self._presenting = True
                self._present(index)
            except _Interrupted:
                continue
            finally:
                self._presenting = False
            if self._index == index:
                self._index = index + 1
            if self._single:
                self._single = False
                self._paused = True
            if self._index >= len(self._words) and not self._streaming:
                self._page_end()
        self._idle.set()

    def _sleep_until(self, deadline: float) -> None:
        """Wait until ``deadline`` while handling commands; raise if one cuts the word short."""
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0 and self._commands.empty():
                return
            try:
                item = self._commands.get(timeout=max(0.0, remaining))
            except queue.Empty:
                return
            if self._handle(*item):
                raise _Interrupted

    def _cut(self) -> None:
        """Cut the word being presented short: silence and a blank braille output."""
        if self._presenting:
            self.speech.stop()
            self.braille.clear()

    def _handle(self, name: str, arg: Any = None) -> bool:
        """Apply a command; True when it interrupts the word being presented.

        A command that interrupts cuts the outputs here, before any earcon it plays.
        """
        now = time.monotonic()
        base = self._current if self._current is not None else max(0, self._index - 1)
        if name == "close":
            self._closing = True
            self._cut()
            return True
        if name == "load":
            words, start, play = arg
            self._cut()
            self._words, self._index, self._current = words, max(0, start), None
            self._streaming, self._paused, self._single = False, not play, False
            return True
        if name == "enter":
            self._cut()
            self._words.append(arg)
            self._streaming = True
            self._index, self._paused, self._single = len(self._words) - 1, False, False
            return True
        if name == "lost":
            self.speech.stop()
            self.braille.clear()
            if self._audio_on():
                self.speech.play_earcon("tracking_lost")
            if self._streaming:
                self._index = len(self._words)
            self._emit(TrackingLost(now))
            return True
        if name == "cue":
            if arg in CUE_BLANKS_GLOVE and not self._presenting:
                self.braille.clear()
            if self._audio_on():
                self.speech.play_earcon(CUE_EARCONS[arg])
            return False
        if name == "mode":
            previous, self._mode = self._mode, arg
            if arg == "audio":
                self.braille.clear()  # a display must not keep showing a stale word
            if previous != arg:
                self._emit(ModeChanged(arg, previous, now))
            return False
        if name == "speed":
            self.pacing = arg
            self._emit(SpeedChanged(arg.reading_speed_wpm, now))
            return False
        if name == "speech":
            self.speech.configure(*arg)
            return False
        if name in ("pause", "resume", "toggle"):
            want = {"pause": True, "resume": False}.get(name, not self._paused)
            if want == self._paused:
                return False
            self._paused, self._single = want, False
            if want and self._presenting and self._current is not None:
                self._cut()
                if self._word_given:
                    self._index = self._current + 1  # paused in the pause after a word
                else:
                    self._index = self._current  # resume gives the interrupted word again
                    self._repeated = True
            self._emit(Paused(want, self._index, now))
            return want
        if not self._words:
            return False
        self._cut()
        if name == "spell":
            self._spell = min(base, len(self._words) - 1)
            return True
        started = self._current is not None
        if name == "repeat":
            target = base
        elif name == "previous":
            target = max(0, base - 1)
        elif name == "next":
            # before any word was given, the next word is the first one
            target = min(len(self._words), base + 1) if started else self._index
        elif name == "next_line":
            target = self._next_line_start(base)
            self._earcon = "next_line"  # heard before the line's first word
        elif name == "previous_line":
            target = self._previous_line_start(base)
        else:
            raise ValueError(f"unknown presenter command {name!r}")
        self._index, self._repeated = target, name in ("repeat", "previous")
        if self._paused:
            self._paused, self._single = False, True
        return True

    def _next_line_start(self, base: int) -> int:
        line = self._words[min(base, len(self._words) - 1)].line
        for j in range(base + 1, len(self._words)):
            if self._words[j].line != line:
                return j
        return len(self._words)

    def _previous_line_start(self, base: int) -> int:
        base = min(base, len(self._words) - 1)
        start = base
        while start > 0 and self._words[start - 1].line == self._words[base].line:
            start -= 1
        if start == 0:
            return 0
        previous = self._words[start - 1].line
        while start > 0 and self._words[start - 1].line == previous:
            start -= 1
        return start

    def _audio_on(self) -> bool:
        return self._mode in ("audio", "both")

    # -- presenting a word -----------------------------------------------------------------

    def _present(self, index: int) -> None:
        word = self._words[index]
        mode = self._mode
        self._current = index
        repeated, self._repeated = self._repeated, False
        self._word_given = False
        if self._earcon is not None:
            earcon, self._earcon = self._earcon, None
            if mode in ("audio", "both"):
                self._sleep_until(time.monotonic() + self.speech.play_earcon(earcon))
        t0 = time.monotonic()
        speech_end = t0
        spoken = False

        def speak() -> None:
            nonlocal speech_end, spoken
            if mode in ("audio", "both") and not spoken:
                spoken = True
                utterance = self.speech.speak(word.text)
                speech_end = utterance.t_s + utterance.duration_s

        self._emit(WordPresented(index, word.text, word.line, mode, word.cells, t0, repeated))
        end = t0
        if mode in ("braille", "both"):
            # The first cell goes out before speech is rendered, so braille is never late.
            end = self._show_cells(word.cells, word.text, t0, after_first=speak)
        speak()
        last_of_line = index + 1 >= len(self._words) or self._words[index + 1].line != word.line
        if mode == "audio":
            gap = AUDIO_LINE_GAP_S if last_of_line else AUDIO_WORD_GAP_S
        else:
            gap = self.pacing.line_gap_s if last_of_line else self.pacing.word_gap_s
        end = max(end, speech_end)
        if mode == "audio":
            # The reading speed paces audio too: a word's slot is 60/wpm, never less than its
            # speech (faster than the speech rate, the speech sets the pace).
            end = max(end, t0 + self.pacing.word_s - gap)
        if last_of_line and not (self._streaming and index + 1 >= len(self._words)):
            # The line-end tone waits for the line's last word to be spoken, never cuts it.
            self._sleep_until(end)
            self._word_given = True
            if mode in ("audio", "both"):
                gap = max(gap, self.speech.play_earcon("line_end"))
            end = time.monotonic()
            self._emit(LineEnded(word.line, end))
        else:
            self._sleep_until(end)
        self._word_given = True
        self._sleep_until(end + gap)

    def _show_cells(
        self, cells: Sequence[Cell], text: str, start: float, after_first: Callable[[], None]
    ) -> float:
        """Present a word's cells from ``start``; returns when the last one ends (deadline)."""
        braille = self.braille
        if not cells:
            after_first()
            return start
        if braille.cells_at_once == 1:
            t = start
            for k, cell in enumerate(cells):
                braille.show((cell,), text)
                if k == 0:
                    after_first()
                t += self.pacing.cell_on_s
                self._sleep_until(t)
                braille.show((), text)  # the blank that separates two equal cells
                if k + 1 < len(cells):
                    t += self.pacing.cell_gap_s
                    self._sleep_until(t)
            return t
        width = braille.cell_count or len(cells)
        chunks = [tuple(cells[i : i + width]) for i in range(0, len(cells), width)]
        t = start
        for k, chunk in enumerate(chunks):
            braille.show(chunk, text)
            if k == 0:
                after_first()
            t += self.pacing.word_cells_s(len(chunk)) + (self.pacing.cell_gap_s if k else 0.0)
            if k + 1 < len(chunks):
                self._sleep_until(t)
        return t

    def _do_spell(self, index: int) -> None:
        """Letters spoken one by one, each with its own (uncontracted) cells."""
        self._spell = None
        word = self._words[index]
        mode = self._mode
        self._current = index
        self._word_given = True  # the word itself was given: a pause here resumes after it
        self._emit(WordSpelled(index, word.text, time.monotonic()))
        letters = BrailleTranslator(1, self.translator.code, self.translator.language).translate(
            word.text
        )
        t = time.monotonic()
        try:
            self._presenting = True
            for pos, letter in enumerate(word.text):
                cells = tuple(
                    c
                    for c, src in zip(letters.cells, letters.input_pos, strict=False)
                    if src == pos
                )
                spoken_end = [t]

                def say(letter: str = letter, spoken_end: list[float] = spoken_end) -> None:
                    if mode in ("audio", "both"):
                        u = self.speech.speak(letter)
                        spoken_end[0] = u.t_s + u.duration_s

                letter_end = t
                if mode in ("braille", "both") and cells:
                    letter_end = self._show_cells(cells, letter, t, after_first=say)
                else:
                    say()
                letter_end = max(letter_end, spoken_end[0])
                t = max(letter_end, t + self.pacing.cell_s) + self.pacing.word_gap_s
                self._sleep_until(t)
        except _Interrupted:
            return
        finally:
            self._presenting = False
        self._index = index + 1

    def _page_end(self) -> None:
        self.braille.clear()
        if self._audio_on():
            self.speech.play_earcon("page_end")
        self._emit(PageEnded(len(self._words), time.monotonic()))
