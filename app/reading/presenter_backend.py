"""The real reading backend: the presenter driving the glove (simulated or on a bus) and speech.

What the TUI and the plain mode ask for goes to :class:`app.presenter.Presenter` (pause, repeat,
spell, next word and line, mode, speed) and to the glove driver (intensity: the driver clamps to
its ceilings and ramps; the emergency stop: the driver zeroes the output from any thread and
latches until :meth:`start` re-arms it). The snapshots the screens draw come from the presenter's
and the glove's own events, so what is shown is what happened. While the user reads, a session
log runs exactly as in ``fingereye demo --headless`` (:mod:`app.reading.live_session`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from app.braille import BrailleTranslator
from app.demo import DemoWord
from app.presenter import PageWord, Presenter, PresenterSettings
from app.presenter import events as pe
from app.reading.backend import (
    HARDWARE_MAX_MA,
    INTENSITY_STEP_MA,
    SPEED_MAX_WPM,
    SPEED_MIN_WPM,
    CalibrationHost,
    CalibrationUnavailable,
    EventKind,
    Listener,
    ReadingMode,
    ReadingSettings,
    ReadingState,
    Tracking,
    braille_problem,
)
from app.reading.live_session import LiveSession, SessionConfig
from app.reading.retranslate import retranslate
from app.sessions.glove_stimulator import DriverStimulator, calibration_settings
from drivers.braille_out.base import BrailleOutput
from drivers.braille_out.glove import GloveHandle
from drivers.cells import Cell
from drivers.glove import events as ge
from drivers.glove.errors import GloveError, StimulationStopped
from drivers.glove.settings import SettingsError, StimulationSettings
from drivers.speech.base import SpeechOutput

log = logging.getLogger(__name__)

WordLoader = Callable[[], Sequence[DemoWord]]
TICK_S = 1.0  # limits and comfort questions are checked once a second


def glove_settings(base: StimulationSettings, settings: ReadingSettings) -> StimulationSettings:
    """The glove's limits and timing for a profile (raises ``SettingsError`` out of range).

    The profile's limit (its comfort maximum, never above the ceiling) is the driver's profile
    intensity, the clinician's ceiling its ceiling. A pulse rate too slow for the driver's
    bursts gets fewer pulses per burst, so a burst still fits in its period. The profile's
    electrode gains go to the driver (which refuses them for a glove with another number of
    electrodes); gains all 1 are no gains, so such a profile suits a glove of either size.
    """
    limit = min(settings.limit_ma, HARDWARE_MAX_MA)
    ceiling = min(settings.ceiling_ma or limit, HARDWARE_MAX_MA)
    stim = dataclasses.replace(base, profile_intensity_ma=limit, clinician_ceiling_ma=ceiling)
    if settings.phase_width_us is not None:
        stim = dataclasses.replace(stim, phase_width_us=int(settings.phase_width_us))
    if settings.pulse_rate_hz is not None:
        rate_hz = max(1, round(settings.pulse_rate_hz))
        most = StimulationSettings().burst_pulses  # the default, not a previous profile's
        pulses = max(1, min(most, rate_hz // base.burst_rate_hz))
        stim = dataclasses.replace(stim, pulse_rate_hz=rate_hz, burst_pulses=pulses)
    gains = settings.electrode_gains
    if gains is not None:
        uniform = all(g == 1.0 for g in gains)
        stim = dataclasses.replace(stim, electrode_gains=None if uniform else tuple(gains))
    return stim


class GuardedBraille(BrailleOutput):
    """The glove as the presenter sees it: while stimulation is latched off, cells are dropped.

    The glove driver refuses cells after a stop or a fault (``StimulationStopped``); here that
    ends the cell, not the presenter's thread, and the backend is told once.
    """

    name = "guarded"

    def __init__(self, inner: BrailleOutput, on_refused: Callable[[GloveError], None]) -> None:
        self.inner = inner
        self._on_refused = on_refused
        self.description = inner.description
        self.cells_at_once = inner.cells_at_once
        self.cell_count = inner.cell_count

    @classmethod
    def check(cls) -> bool:
        return True

    def show(self, cells: Sequence[Cell], text: str | None = None) -> None:
        try:
            self.inner.show(cells, text)
        except GloveError as exc:
            self._on_refused(exc)

    def clear(self) -> None:
        try:
            self.inner.clear()
        except GloveError:  # a latched or dead glove is blank already (its watchdog sees to it)
            log.warning("clearing the glove failed", exc_info=True)

    def close(self) -> None:
        self.inner.close()


class PresenterReadingBackend(CalibrationHost):
    """The presenter and the glove behind the :class:`~app.reading.backend.ReadingBackend` seam.

    Args:
        loader: the page's words (OCR; called in :meth:`load`, a worker).
        braille: where cells go (the glove's ``GloveBraille``, or a recording in tests).
        speech: the speech output (shared with the app's self-voicing).
        driver: the glove driver behind ``braille``; intensity and the emergency stop go to it.
        settings: the profile's reading settings to start with.
        session: where reading sessions are logged (None: not logged, for tests).
        glove_name: how the session log names the glove ("simulated", "i2c-1").
    """

    def __init__(
        self,
        loader: WordLoader,
        braille: BrailleOutput,
        speech: SpeechOutput,
        *,
        driver: GloveHandle | None = None,
        settings: ReadingSettings | None = None,
        presenter_settings: PresenterSettings | None = None,
        session: SessionConfig | None = None,
        glove_name: str = "none",
    ) -> None:
        self._loader = loader
        self._speech = speech
        self._driver = driver
        self._glove_name = glove_name
        self._lock = threading.RLock()
        self._guard = self._lock
        self._listeners: list[Listener] = []
        self._words: list[DemoWord] = []
        self._braille = GuardedBraille(braille, self._glove_refused)
        s = settings or ReadingSettings(ReadingMode.BRAILLE, 60, 2.0, 6.0, "")
        ps = presenter_settings or PresenterSettings(
            mode=ReadingMode(s.mode).value, reading_speed_wpm=s.speed_wpm
        )
        self._presenter = Presenter(self._braille, speech, settings=ps)
        self._presenter.add_listener(self._on_presenter)
        self._settings = s
        self._state = ReadingState(
            mode=ReadingMode(ps.mode),
            speed_wpm=ps.reading_speed_wpm,
            braille_grade=ps.grade,
            braille_code=ps.code.lower(),
        )
        self._session_config = session
        self._live: LiveSession | None = None
        self._start_requested = threading.Event()  # start() before the session is open
        self._wake = threading.Event()
        self._closed = threading.Event()
        self._run_done = threading.Event()
        self._run_done.set()
        self._refusal_told = False
        self._measure_after = 0.0  # telemetry seconds before this (monotonic) are stale
        self._given = False  # a word of this page has been presented (the presenter's "started")
        if driver is not None:
            driver.add_listener(self._on_glove)
        self._presenter.start()
        self._apply_quietly(s)

    # -- state and listeners ------------------------------------------------------------------

    def _set(self, **changes: Any) -> None:
        with self._lock:
            self._state = dataclasses.replace(self._state, **changes)

    def _word_fields(self, index: int) -> dict[str, Any]:
        w = self._words[index]
        return {"word_index": index, "word": w.text, "cells": w.cells, "line": w.line}

    @property
    def presenter(self) -> Presenter:
        return self._presenter

    @property
    def driver(self) -> GloveHandle | None:
        return self._driver

    @property
    def session(self) -> LiveSession | None:
        """The session being logged now, if any."""
        return self._live

    # -- events from the presenter (its thread) and the glove (the driver's event thread) -------

    def _on_presenter(self, event: pe.PresenterEvent) -> None:
        if isinstance(event, pe.WordPresented):
            with self._lock:
                known = 0 <= event.index < len(self._words)
            fields = {"word_index": event.index, "word": event.text, "line": event.line}
            fields["cells"] = tuple(event.cells)
            if known:
                self._given = True
                self._change(EventKind.WORD, event.text, **fields)
        elif isinstance(event, pe.WordSpelled):
            self._change(EventKind.SPELL, ", ".join(event.text))
        elif isinstance(event, pe.Paused):
            # start() and pause() said so already; this catches a pause from elsewhere (the
            # braille display's keys).
            st = self.state()
            if st.playing == event.paused and st.stimulation_on:
                kind = EventKind.PAUSED if event.paused else EventKind.PLAYING
                tracking = Tracking.PAUSED if event.paused else Tracking.FOLLOWING
                self._change(kind, playing=not event.paused, tracking=tracking)
        elif isinstance(event, pe.PageEnded):
            self._change(EventKind.END, playing=False, tracking=Tracking.END)
        elif isinstance(event, pe.TrackingLost):
            self._change(EventKind.TRACKING, tracking=Tracking.LOST)

    def _on_glove(self, event: object) -> None:
        if isinstance(event, ge.EmergencyStop):
            if self.state().stimulation_on:  # a stop from elsewhere (voice, another thread)
                self._presenter.pause()
                self._speech.stop()
                self._change(
                    EventKind.STOPPED,
                    event.source,
                    playing=False,
                    stimulation_on=False,
                    tracking=Tracking.STOPPED,
                )
        elif isinstance(event, ge.FaultEvent):
            if self.state().stimulation_on:
                self._presenter.pause()
                what = f"glove fault, {event.kind.value}" + (
                    f" on electrode {event.electrode + 1}" if event.electrode is not None else ""
                )
                self._change(
                    EventKind.ERROR,
                    f"{what}: stimulation off. Press P to try again",
                    playing=False,
                    stimulation_on=False,
                    tracking=Tracking.STOPPED,
                    message=what,
                )
        elif isinstance(event, ge.TelemetrySecond):
            if time.monotonic() < self._measure_after:
                return  # a second begun before the last change: its mean is the old current
            currents = [e.mean_current_ma for e in event.electrodes if e.pulses]
            flowing = round(max(currents), 2) if currents else None
            if flowing != self.state().flowing_ma:
                self._change(EventKind.STATUS, flowing_ma=flowing)
        elif isinstance(event, ge.IntensityChanged):
            self._set(limit_ma=event.limit_ma)

    def _glove_refused(self, exc: GloveError) -> None:
        """A cell the glove would not take: stimulation is latched off (the glove said why)."""
        if not self._refusal_told:
            self._refusal_told = True
            log.warning("glove refused a cell: %s", exc)

    # -- blocking parts, run in workers ---------------------------------------------------------

    def load(self) -> None:
        try:
            words = list(self._loader())
        except Exception as exc:  # OCR or translation failed: the UI says so, it does not crash
            log.exception("loading the page failed")
            self._change(EventKind.ERROR, str(exc), tracking=Tracking.FAILED, message=str(exc))
            return
        with self._lock:
            self._words = words
            self._given = False
            playing = self._state.playing and self._state.stimulation_on
        if not words:
            self._change(EventKind.LOADED, tracking=Tracking.END, loaded=True, word_count=0)
            return
        # Reading starts only once the session is open (run() does it); a start pressed before
        # the page was ready is honoured then.
        self._presenter.load_page(self._page(), 0, play=playing and self._session_ready())
        self._change(
            EventKind.LOADED,
            tracking=Tracking.FOLLOWING if playing else Tracking.READY,
            loaded=True,
            word_count=len(words),
            **self._word_fields(0),
        )

    def _page(self) -> list[PageWord]:
        return [PageWord(w.text, w.line, tuple(w.cells)) for w in self._words]

    def _session_ready(self) -> bool:
        return self._session_config is None or self._live is not None

    def run(self, stop: threading.Event) -> None:
        """Keep the session log, the limits and the comfort questions going until ``stop``."""
        self._run_done.clear()
        try:
            next_tick = 0.0
            while not stop.is_set() and not self._closed.is_set():
                self._wake.wait(0.1)
                self._wake.clear()
                if self._start_requested.is_set():
                    self._start_requested.clear()
                    self._begin()
                live = self._live
                if live is not None:
                    now = live.clock()
                    if now >= next_tick:
                        next_tick = now + TICK_S
                        self._tick(live)
        finally:
            self._end_session()
            self._run_done.set()

    def _begin(self) -> None:
        """Open the session (first start) and then read: the log never misses a word."""
        if self._session_config is not None and self._live is None:
            st = self.state()
            try:
                self._live = LiveSession.open(
                    self._session_config,
                    st,
                    self._settings,
                    self._presenter,
                    self._driver,
                    self._speech,
                    self._glove_name,
                    on_limit=self._limit_reached,
                )
            except Exception as exc:  # the log failing must not stop reading (the user is told)
                log.exception("the session log could not be opened")
                self._change(EventKind.ERROR, f"this session is not being saved: {exc}")
            live = self._live
            if live is not None and not live.may_start():
                self._change(
                    EventKind.LIMIT,
                    "today's reading time is used up",
                    playing=False,
                    tracking=Tracking.STOPPED,
                    message="daily reading time used up",
                )
                return
        if self.state().playing:
            self._go()

    def _tick(self, live: LiveSession) -> None:
        asked, notice = live.tick(ask_comfort=self._calibration is None)
        if notice is not None and not notice.reached:
            # Spoken by the monitor already; the plain mode prints it, the TUI only redraws.
            minutes = max(1, round(notice.remaining_s / 60))
            which = "this session" if notice.limit == "session" else "today"
            self._change(EventKind.STATUS, f"reading time: {minutes} min left {which}")
        question = "comfort" if live.comfort_waiting() else ""
        if self._calibration is None and question != self.state().question:
            self._change(EventKind.STATUS, "comfort question" if asked else "", question=question)

    def _end_session(self) -> None:
        live, self._live = self._live, None
        if live is not None:
            live.close()

    # -- commands (any thread; no device I/O except the emergency stop and intensity) ----------

    def _go(self) -> None:
        """Present from where reading is (the page's start after its end)."""
        st = self.state()
        if not self._words:
            return
        if st.tracking is Tracking.END or self._presenter.position >= len(self._words):
            self._presenter.load_page(self._page(), 0, play=True)
            self._set(**self._word_fields(0))
        else:
            self._presenter.resume()

    def start(self) -> None:
        if self._refused_while_calibrating():
            return
        live = self._live
        if live is not None and live.limit_reached() is not None:
            self._change(EventKind.LIMIT, "reading time limit reached")
            return
        st = self.state()
        if not st.stimulation_on:
            # The explicit re-arm after an emergency stop or a fault: the user asked to read.
            if self._driver is not None and self._driver.fault is not None:
                try:
                    self._driver.rearm()
                except StimulationStopped as exc:
                    self._change(EventKind.ERROR, str(exc), message=str(exc))
                    return
            self._refusal_told = False
        restart = st.tracking is Tracking.END
        fields = self._word_fields(0) if restart and self._words else {}
        self._change(
            EventKind.PLAYING,
            playing=True,
            stimulation_on=True,
            message="",
            tracking=Tracking.FOLLOWING if self._words else st.tracking,
            **fields,
        )
        if self._session_ready():
            self._go()
        else:
            self._start_requested.set()
            self._wake.set()

    def resume(self) -> None:
        self.start()

    def pause(self) -> None:
        self._presenter.pause()
        self._change(EventKind.PAUSED, playing=False, tracking=Tracking.PAUSED)

    def _navigate(self, action: Callable[[], None]) -> None:
        if self._refused_while_calibrating():
            return
        st = self.state()
        if not self._words:
            return
        if not st.stimulation_on:
            self._change(EventKind.LIMIT, "stimulation is off, press P to read again")
            return
        if not self._session_ready():
            # The log starts with the first word given: open it first, then present.
            self._start_requested.set()
            self._wake.set()
        action()

    def repeat(self) -> None:
        self._navigate(self._presenter.repeat_word)

    def spell(self) -> None:
        self._navigate(self._presenter.spell_word)

    def next(self) -> None:
        st = self.state()
        if st.word_index + 1 >= st.word_count:
            self._change(EventKind.LIMIT, "last word")
            return
        if self._given:
            self._navigate(self._presenter.next_word)
        else:
            # The screen shows the first word as the current one before any was given; the
            # presenter's "next" would give that first word, the user means the one after it.
            self._navigate(lambda: self._present_once(st.word_index + 1))

    def _present_once(self, index: int) -> None:
        """Present word ``index`` once, then stay paused (the presenter's repeat of it)."""
        self._presenter.load_page(self._page(), index + 1, play=False)
        self._presenter.repeat_word()

    def previous(self) -> None:
        if self.state().word_index == 0:
            self._change(EventKind.LIMIT, "first word")
            return
        self._navigate(self._presenter.previous_word)

    def next_line(self) -> None:
        st = self.state()
        with self._lock:
            later = any(w.line != st.line for w in self._words[st.word_index + 1 :])
        if not later:
            self._change(EventKind.LIMIT, "last line")
            return
        self._navigate(self._presenter.next_line)

    def set_mode(self, mode: ReadingMode) -> None:
        mode = ReadingMode(mode)
        self._presenter.set_mode(mode.value)
        self._change(EventKind.MODE, mode.value, mode=mode)

    def set_speed(self, speed_wpm: int) -> None:
        clamped = max(SPEED_MIN_WPM, min(SPEED_MAX_WPM, int(speed_wpm)))
        most = "the most" if clamped == SPEED_MAX_WPM else "the least"
        if clamped == self.state().speed_wpm:
            self._change(EventKind.LIMIT, f"speed {clamped} words per minute, {most}")
            return
        self._presenter.set_speed(clamped)
        said = most if clamped != int(speed_wpm) else str(clamped)  # clamped: said so
        self._change(EventKind.SPEED, said, speed_wpm=clamped)

    def set_intensity(self, intensity_ma: float) -> None:
        if self._refused_while_calibrating():
            return
        st = self.state()
        wanted = round(float(intensity_ma) / INTENSITY_STEP_MA) * INTENSITY_STEP_MA
        if self._driver is not None:
            # The driver clamps to its ceilings and ramps; what it settles on is what is shown.
            clamped = round(self._driver.set_intensity(max(0.0, wanted)), 3)
            limit = self._driver.limit_ma
        else:
            limit = st.limit_ma
            clamped = max(0.0, min(limit, wanted))
        if clamped == st.intensity_ma and wanted != clamped:
            what = "ceiling" if wanted > clamped else "minimum"
            self._change(EventKind.LIMIT, f"{what} {clamped:g} milliamps", limit_ma=limit)
            return
        detail = "at the ceiling" if wanted > clamped else ""
        # The glove ramps (0.5 mA per 100 ms) and reports whole seconds: until a second that
        # began after the ramp has been measured, no stale "measured on the glove" is shown.
        ramp_s = abs(clamped - st.intensity_ma) / INTENSITY_STEP_MA * 0.1
        self._measure_after = time.monotonic() + 1.0 + ramp_s
        self._change(
            EventKind.INTENSITY, detail, intensity_ma=clamped, limit_ma=limit, flowing_ma=None
        )

    def stronger(self) -> None:
        self.set_intensity(self.state().intensity_ma + INTENSITY_STEP_MA)

    def weaker(self) -> None:
        self.set_intensity(self.state().intensity_ma - INTENSITY_STEP_MA)

    def set_braille(self, grade: int, code: str) -> None:
        problem = braille_problem(grade, code)
        if problem:
            self._change(EventKind.LIMIT, problem)
            return
        self._set_braille_quietly(grade, code.lower())
        self._change(EventKind.BRAILLE, f"grade {grade} {code.upper()}")

    def _set_braille_quietly(self, grade: int, code: str) -> None:
        """Re-translate the page and give it to the presenter where it was (playing or not)."""
        self._presenter.translator = BrailleTranslator(grade, code)
        with self._lock:
            words = list(self._words)
        new = retranslate(words, grade, code) if words else []
        with self._lock:
            st = self._state
            if words:
                self._words = new
            fields = self._word_fields(st.word_index) if new and st.word_index < len(new) else {}
            self._state = dataclasses.replace(st, braille_grade=grade, braille_code=code, **fields)
            playing = st.playing and st.stimulation_on
        if new:
            self._presenter.load_page(self._page(), st.word_index, play=playing)

    def apply(self, settings: ReadingSettings) -> None:
        if settings.braille_grade is not None:
            grade = settings.braille_grade
            code = (settings.braille_code or self.state().braille_code).lower()
            st = self.state()
            changed = (grade, code) != (st.braille_grade, st.braille_code)
            if changed and braille_problem(grade, code) is None:
                self._set_braille_quietly(grade, code)
        try:
            self._apply_quietly(settings)
        except SettingsError as exc:  # a profile the glove cannot take: said, nothing changed
            self._change(EventKind.ERROR, str(exc), message=str(exc))
            return
        self._change(EventKind.PROFILE, settings.profile)

    def _apply_quietly(self, settings: ReadingSettings) -> None:
        limit = min(settings.limit_ma, HARDWARE_MAX_MA)
        intensity = min(settings.intensity_ma, limit)
        if self._driver is not None:
            stim = glove_settings(self._driver.settings, settings)
            self._driver.update_settings(stim)
            intensity = round(self._driver.set_intensity(intensity, "settings"), 3)
            limit = self._driver.limit_ma
        mode = ReadingMode(settings.mode)
        self._presenter.set_mode(mode.value)
        self._presenter.set_speed(settings.speed_wpm)
        if any(
            v is not None
            for v in (settings.speech_rate_wpm, settings.speech_volume, settings.speech_voice)
        ):
            self._presenter.set_speech(
                settings.speech_rate_wpm, settings.speech_volume, settings.speech_voice
            )
        self._settings = settings
        self._set(
            mode=mode,
            speed_wpm=settings.speed_wpm,
            limit_ma=limit,
            intensity_ma=intensity,
            profile=settings.profile,
        )

    def answer_comfort(self, text: str, via: str = "key") -> bool:
        """A comfort rating (1-5) for the question asked; False when none is waiting."""
        live = self._live
        if live is None or not live.comfort_waiting():
            return False
        if live.answer_comfort(text, via) is None:
            return False
        self._change(EventKind.STATUS, "comfort noted", question="")
        return True

    def emergency_stop(self, source: str = "tui") -> None:
        # The glove first: its stop sets a flag the heartbeat honours at once and zeroes the
        # board; then speech; then the presenter, so it does not give the next word. A running
        # calibration is told first (a flag and a queue, no device: the stop is not delayed), so
        # it knows why its stimulus ended.
        self._abort_calibration("emergency")
        if self._driver is not None:
            self._driver.emergency_stop(source)
        self._braille.clear()
        self._speech.stop()
        self._presenter.pause()
        self._change(
            EventKind.STOPPED, playing=False, stimulation_on=False, tracking=Tracking.STOPPED
        )

    @contextlib.contextmanager
    def _calibration_stimulator(
        self, ceiling_ma: float, phase_width_us: int | None, pulse_rate_hz: float | None
    ) -> Iterator[DriverStimulator]:
        """The glove for a calibration: reading paused, every driver limit at the run's ceiling
        (as `fingereye sessions calibrate` opens it), the profile's limits back afterwards."""
        driver = self._driver
        if driver is None:
            raise CalibrationUnavailable("no glove is connected")
        if self.state().playing:
            self.pause()
        self._braille.clear()
        if driver.fault is not None:
            # Starting a calibration is an explicit request for stimulation, as P is.
            driver.rearm()
        self._refusal_told = False
        reading = driver.settings
        # up to the run's ceiling; the glove service still holds it to the clinician's
        driver.update_settings(
            calibration_settings(ceiling_ma, phase_width_us, pulse_rate_hz), calibration=True
        )
        stimulator = DriverStimulator(driver)
        try:
            yield stimulator
        finally:
            with contextlib.suppress(StimulationStopped):
                stimulator.stop()
            driver.update_settings(reading)
            # Back to the reading intensity (calibrate() left the glove at zero).
            level = round(driver.set_intensity(self.state().intensity_ma, "settings"), 3)
            self._set(intensity_ma=level, limit_ma=driver.limit_ma)

    def _limit_reached(self) -> None:
        """At a prolonged-use limit (after the ramp down): reading stops and stays stopped."""
        self._presenter.pause()
        self._braille.clear()
        self._change(
            EventKind.LIMIT,
            "reading time limit reached, stimulation off",
            playing=False,
            stimulation_on=False,
            tracking=Tracking.STOPPED,
            message="reading time limit reached",
        )

    def close(self) -> None:
        self._closed.set()
        self._wake.set()
        # The run worker ends the session; wait for it so the log's end lands before we go.
        self._run_done.wait(5.0)
        self._end_session()
        with self._lock:
            self._listeners.clear()
        if self._driver is not None:
            self._driver.remove_listener(self._on_glove)
        self._presenter.close()
