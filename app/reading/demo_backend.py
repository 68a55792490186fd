"""The default reading backend: the bundled sample page, paced word by word.

Assembled only from what exists today (the sample page's OCR words, the liblouis wrapper's cells,
a braille output and a speech output); the real presenter, glove and follower replace it through
:class:`app.reading.backend.ReadingBackend`. All device I/O happens in the thread running
:meth:`run`; commands only change the state and wake that thread, so the UI thread never blocks
on a device.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from app.demo import DemoWord
from app.reading.backend import (
    HARDWARE_MAX_MA,
    INTENSITY_STEP_MA,
    SPEED_MAX_WPM,
    SPEED_MIN_WPM,
    CalibrationHost,
    EventKind,
    Listener,
    ReadingMode,
    ReadingSettings,
    ReadingState,
    Tracking,
)
from app.sessions.errors import CalibrationAborted
from drivers.braille_out.base import BrailleOutput
from drivers.cells import Cell
from drivers.speech.base import SpeechOutput

log = logging.getLogger(__name__)

WordLoader = Callable[[], Sequence[DemoWord]]


def page_loader(
    page: str | Path | None = None, grade: int = 2, code: str = "ueb", language: str = "en"
) -> WordLoader:
    """Words of a page image, by default the bundled sample (OCR takes about a second: call it
    in a worker)."""

    def load() -> Sequence[DemoWord]:
        from app.demo import page_words, sample_page_path

        return page_words(Path(page) if page else sample_page_path(), grade, code, language)

    return load


class DemoReadingBackend(CalibrationHost):
    """Reads a list of words to a braille output and a speech output at the chosen pace."""

    def __init__(
        self,
        loader: WordLoader,
        braille: BrailleOutput,
        speech: SpeechOutput,
        settings: ReadingSettings | None = None,
    ) -> None:
        self._loader = loader
        self._braille = braille
        self._speech = speech
        self._cv = threading.Condition()
        self._guard = self._cv
        self._words: list[DemoWord] = []
        self._listeners: list[Listener] = []
        self._generation = 0  # bumped by every command that changes what is presented
        self._pending: str | None = None  # "word" or "spell": present once even when paused
        self._presented_generation = -1
        self._calibration_stop = threading.Event()
        s = settings or ReadingSettings(ReadingMode.BRAILLE, 60, 2.0, 6.0, "")
        self._state = ReadingState(
            mode=s.mode,
            speed_wpm=s.speed_wpm,
            limit_ma=min(s.limit_ma, HARDWARE_MAX_MA),
            intensity_ma=min(s.intensity_ma, s.limit_ma),
            profile=s.profile,
        )

    # -- state and listeners ------------------------------------------------------------------

    def _word_fields(self, index: int) -> dict[str, Any]:
        w = self._words[index]
        return {"word_index": index, "word": w.text, "cells": w.cells, "line": w.line}

    # -- blocking parts, run in workers ---------------------------------------------------------

    def load(self) -> None:
        try:
            words = list(self._loader())
        except Exception as exc:  # OCR or translation failed: the UI says so, it does not crash
            log.exception("loading the page failed")
            self._change(EventKind.ERROR, str(exc), tracking=Tracking.FAILED, message=str(exc))
            return
        with self._cv:
            self._words = words
        if not words:
            self._change(EventKind.LOADED, tracking=Tracking.END, loaded=True, word_count=0)
            return
        playing = self.state().playing  # "read" may be pressed before the page is ready
        self._change(
            EventKind.LOADED,
            tracking=Tracking.FOLLOWING if playing else Tracking.READY,
            loaded=True,
            word_count=len(words),
            **self._word_fields(0),
        )

    def run(self, stop: threading.Event) -> None:
        """Present words until ``stop`` is set; every wait wakes on a command."""
        while not stop.is_set():
            with self._cv:
                while not stop.is_set() and not self._has_work():
                    self._cv.wait(0.25)
                if stop.is_set():
                    break
                st = self._state
                action = self._pending or "word"
                self._pending = None
                generation = self._generation
                word = self._words[st.word_index]
            if action == "spell":
                self._present_spelling(word, st, generation, stop)
                continue
            # A word asked for (next, repeat) cuts off what is being said; a paced word waits for
            # an announcement to finish rather than cutting it off.
            self._present(word, st, interrupt=action == "word" and self._was_commanded(generation))
            self._change(EventKind.WORD, word.text)
            word_s = 60.0 / st.speed_wpm
            self._wait_while(generation, stop, word_s)
            if st.mode.has_audio:
                self._wait_for_speech(generation, stop, word_s * 4)
            with self._cv:
                moved = generation != self._generation
                if not moved and self._state.playing:
                    self._advance_locked(word_s)
                    continue
                idle = not self._state.playing and self._pending is None
            # A command moved or paused us: obey it and do not advance; when nothing else is to
            # be presented, stimulation stops rather than holding a cell on the skin.
            if idle:
                self._braille.clear()
        self._braille.clear()

    def _has_work(self) -> bool:
        st = self._state
        if not st.loaded or not self._words or not st.stimulation_on:
            return False
        return self._pending is not None or st.playing

    def _advance_locked(self, word_s: float) -> None:
        st = self._state
        nxt = st.word_index + 1
        if nxt >= len(self._words):
            self._cv.release()
            try:
                self._braille.clear()
                self._change(EventKind.END, playing=False, tracking=Tracking.END)
            finally:
                self._cv.acquire()
            return
        fields = self._word_fields(nxt)
        line_end = self._words[nxt].line != st.line
        self._state = dataclasses.replace(self._state, **fields)  # type: ignore[arg-type]
        if line_end:  # a longer pause at a line end, as a braille reader has
            self._cv.wait(word_s * 0.5)

    def _was_commanded(self, generation: int) -> bool:
        commanded = generation != self._presented_generation
        self._presented_generation = generation
        return commanded

    def _present(self, word: DemoWord, st: ReadingState, interrupt: bool = True) -> None:
        if st.mode.has_braille and st.stimulation_on:
            self._braille.show(word.cells, word.text)
        else:
            self._braille.clear()
        if st.mode.has_audio:
            self._speech.speak(word.text, interrupt=interrupt)

    def _present_spelling(
        self, word: DemoWord, st: ReadingState, generation: int, stop: threading.Event
    ) -> None:
        letters = ", ".join(word.text)
        self._change(EventKind.SPELL, letters)
        self._speech.speak(letters)
        if st.mode.has_braille and st.stimulation_on:
            for cell in word.cells:
                self._braille.show((cell,), word.text)
                if not self._wait_while(generation, stop, 0.6):
                    return
            self._braille.show(word.cells, word.text)

    def _wait_while(self, generation: int, stop: threading.Event, seconds: float) -> bool:
        """Sleep up to ``seconds``; False as soon as a command or ``stop`` interrupts."""
        deadline = time.monotonic() + seconds
        with self._cv:
            while not stop.is_set() and generation == self._generation:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return True
                self._cv.wait(remaining)
        return False

    def _wait_for_speech(self, generation: int, stop: threading.Event, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline and not stop.is_set():
            if self._speech.wait(timeout_s=0.05):
                return
            with self._cv:
                if generation != self._generation:
                    return

    # -- commands (any thread, no device I/O except emergency stop) ----------------------------

    def _move(
        self, index: int | None, pending: str = "word", kind: EventKind = EventKind.WORD
    ) -> None:
        if self._refused_while_calibrating():
            return
        with self._cv:
            if not self._words:
                return
            self._generation += 1
            self._pending = pending
            fields = self._word_fields(index) if index is not None else {}
        if index is not None:
            self._change(kind, **fields)
        else:
            with self._cv:
                self._cv.notify_all()

    def start(self) -> None:
        if self._refused_while_calibrating():
            return
        with self._cv:
            st = self._state
            restart = st.tracking is Tracking.END or not self._words
            self._generation += 1
        fields = self._word_fields(0) if restart and self._words else {}
        self._change(
            EventKind.PLAYING,
            playing=True,
            stimulation_on=True,
            tracking=Tracking.FOLLOWING if self._words else st.tracking,
            **fields,
        )

    def resume(self) -> None:
        self.start()

    def pause(self) -> None:
        with self._cv:
            self._generation += 1
        self._change(EventKind.PAUSED, playing=False, tracking=Tracking.PAUSED)

    def repeat(self) -> None:
        self._move(None)

    def spell(self) -> None:
        self._move(None, pending="spell")

    def next(self) -> None:
        st = self.state()
        if st.word_index + 1 >= st.word_count:
            self._change(EventKind.LIMIT, "last word")
            return
        self._move(st.word_index + 1)

    def previous(self) -> None:
        st = self.state()
        if st.word_index == 0:
            self._change(EventKind.LIMIT, "first word")
            return
        self._move(st.word_index - 1)

    def next_line(self) -> None:
        with self._cv:
            st = self._state
            target = next(
                (
                    i
                    for i in range(st.word_index + 1, len(self._words))
                    if self._words[i].line != st.line
                ),
                None,
            )
        if target is None:
            self._change(EventKind.LIMIT, "last line")
            return
        self._move(target)

    def set_mode(self, mode: ReadingMode) -> None:
        mode = ReadingMode(mode)
        with self._cv:
            self._generation += 1
        self._change(EventKind.MODE, mode.value, mode=mode)

    def set_speed(self, speed_wpm: int) -> None:
        clamped = max(SPEED_MIN_WPM, min(SPEED_MAX_WPM, int(speed_wpm)))
        if clamped == self.state().speed_wpm:
            self._change(EventKind.LIMIT, f"speed {clamped} words per minute is the limit")
            return
        self._change(EventKind.SPEED, str(clamped), speed_wpm=clamped)

    def set_intensity(self, intensity_ma: float) -> None:
        if self._refused_while_calibrating():
            return
        st = self.state()
        wanted = round(float(intensity_ma) / INTENSITY_STEP_MA) * INTENSITY_STEP_MA
        clamped = max(0.0, min(st.limit_ma, wanted))
        if clamped == st.intensity_ma and wanted != clamped:
            what = "ceiling" if wanted > clamped else "minimum"
            self._change(EventKind.LIMIT, f"{what} {_ma(clamped)}")
            return
        detail = "at the ceiling" if wanted > clamped else ""
        self._change(EventKind.INTENSITY, detail, intensity_ma=clamped)

    def stronger(self) -> None:
        self.set_intensity(self.state().intensity_ma + INTENSITY_STEP_MA)

    def weaker(self) -> None:
        self.set_intensity(self.state().intensity_ma - INTENSITY_STEP_MA)

    def apply(self, settings: ReadingSettings) -> None:
        limit = min(settings.limit_ma, HARDWARE_MAX_MA)
        self._change(
            EventKind.PROFILE,
            settings.profile,
            mode=ReadingMode(settings.mode),
            speed_wpm=settings.speed_wpm,
            limit_ma=limit,
            intensity_ma=min(settings.intensity_ma, limit),
            profile=settings.profile,
        )

    def emergency_stop(self) -> None:
        with self._cv:
            self._generation += 1
            self._pending = None
        # A running calibration learns why its stimulus ends (a flag and a queue: no delay).
        self._abort_calibration("emergency")
        self._calibration_stop.set()
        # Silence first, then tell anyone: the outputs must be blank before this returns.
        self._braille.clear()
        self._speech.stop()
        self._change(
            EventKind.STOPPED, playing=False, stimulation_on=False, tracking=Tracking.STOPPED
        )

    @contextlib.contextmanager
    def _calibration_stimulator(
        self, ceiling_ma: float, phase_width_us: int | None, pulse_rate_hz: float | None
    ) -> Iterator[BrailleStimulator]:
        """The braille output as the calibration's glove (the demo has no current to set)."""
        with self._cv:
            self._generation += 1  # whatever was being presented stops
        if self.state().playing:
            self.pause()
        self._calibration_stop.clear()
        stimulator = BrailleStimulator(self._braille, ceiling_ma, self._calibration_stop)
        try:
            yield stimulator
        finally:
            stimulator.stop()

    def close(self) -> None:
        self._calibration_stop.set()
        with self._cv:
            self._generation += 1
            self._listeners.clear()
            self._cv.notify_all()
        self._braille.clear()


class BrailleStimulator:
    """Calibration's ``Stimulator`` over a braille output: each stimulus is the cell shown for
    its time, and the current asked for is kept (``levels_ma``) where no glove can take it."""

    def __init__(self, braille: BrailleOutput, ceiling_ma: float, stopped: threading.Event) -> None:
        self.braille = braille
        self.ceiling_ma = ceiling_ma
        self.stopped = stopped
        self.intensity_ma = 0.0
        self.presented: list[tuple[Cell, float]] = []  # (cell, intensity) of every stimulus

    def set_intensity_ma(self, intensity_ma: float, electrode: int | None = None) -> None:
        # As the glove driver would: never above the run's ceiling.
        self.intensity_ma = max(0.0, min(self.ceiling_ma, intensity_ma))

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


def _ma(value: float) -> str:
    return f"{value:g} milliamps"
