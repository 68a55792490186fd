"""The one interface the TUI and the plain mode drive: a reading backend.

The screens never talk to the presenter, the glove or the follower directly; they call a
:class:`ReadingBackend` and redraw from the :class:`ReadingState` snapshots it publishes. The
implementations are :mod:`app.reading.follow_backend` (the fingertip camera followed over the
page) and :mod:`app.reading.presenter_backend` ("read to me": the page paced without a finger),
both assembled by :func:`app.reading.engine.open_reading`.

Threading contract: commands (``pause``, ``next`` ...) may be called from any thread and return at
once without device I/O, except :meth:`ReadingBackend.emergency_stop`, which must silence every
output before it returns. ``load`` and ``run`` block and are run in worker threads. Listeners are
called from whichever thread made the change, so a UI must hand events to its own loop (Textual's
``post_message`` is thread-safe).
"""

from __future__ import annotations

import dataclasses
import enum
import logging
import threading
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

from drivers.cells import Cell

if TYPE_CHECKING:
    from app.sessions.stimulator import Stimulator

#: Stimulation bounds the UI offers; the glove driver enforces its own limits whatever we ask.
INTENSITY_STEP_MA = 0.5
HARDWARE_MAX_MA = 10.0
SPEED_STEP_WPM = 10
SPEED_MIN_WPM = 10
SPEED_MAX_WPM = 400


class ReadingMode(enum.StrEnum):
    BRAILLE = "braille"
    AUDIO = "audio"
    BOTH = "both"

    def next(self) -> ReadingMode:
        order = list(ReadingMode)
        return order[(order.index(self) + 1) % len(order)]

    @property
    def has_braille(self) -> bool:
        return self is not ReadingMode.AUDIO

    @property
    def has_audio(self) -> bool:
        return self is not ReadingMode.BRAILLE


class Tracking(enum.StrEnum):
    """What the fingertip follower is doing, in the user's words."""

    LOADING = "loading the page"
    READY = "ready"
    FOLLOWING = "following the line"
    PAUSED = "paused"
    LOST = "lost the line"
    END = "end of page"
    STOPPED = "stopped"
    FAILED = "page could not be read"
    # The fingertip follower's states (from its events), and why it cannot see the page.
    DRIFT_ABOVE = "drifting above the line"
    DRIFT_BELOW = "drifting below the line"
    LINE_END = "end of the line"
    FOUND = "found the line again"
    CAMERA_DARK = "camera too dark"
    CAMERA_BRIGHT = "camera dazzled"
    CAMERA_BLURRED = "camera view blurred"
    NO_PAGE = "no page under the camera"
    NO_CAMERA = "no picture from the camera"


class EventKind(enum.StrEnum):
    LOADED = "loaded"
    WORD = "word"
    SPELL = "spell"
    PLAYING = "playing"
    PAUSED = "paused"
    END = "end"
    MODE = "mode"
    SPEED = "speed"
    INTENSITY = "intensity"
    LIMIT = "limit"  # a request was clamped at a bound (ceiling, zero, speed range)
    STOPPED = "stopped"  # emergency stop
    TRACKING = "tracking"  # the follower's state changed (lost the line, found it again)
    PROFILE = "profile"
    BRAILLE = "braille"  # the braille grade or code changed (the page is re-translated)
    ERROR = "error"
    STATUS = "status"  # a silent update (the current measured on the glove, a question answered)


@dataclass(frozen=True)
class ReadingState:
    """A snapshot of everything the Reading screen shows."""

    word: str = ""
    cells: tuple[Cell, ...] = ()
    word_index: int = 0  # 0-based position of the current word
    word_count: int = 0
    line: int = 0  # 0-based line of the current word
    mode: ReadingMode = ReadingMode.BRAILLE
    intensity_ma: float = 0.0
    limit_ma: float = HARDWARE_MAX_MA  # the highest intensity allowed now (clinician ceiling)
    speed_wpm: int = 60
    tracking: Tracking = Tracking.LOADING
    playing: bool = False
    stimulation_on: bool = True  # False after an emergency stop until reading is started again
    loaded: bool = False
    profile: str = ""
    message: str = ""  # the last error, in one line
    flowing_ma: float | None = None  # the current the glove measured last second (None: none)
    # "comfort" while the app waits for a 1-5 comfort rating; "calibration" while a guided
    # calibration runs (it waits for yes or no)
    question: str = ""
    braille_grade: int = 2
    braille_code: str = "ueb"

    @property
    def position_label(self) -> str:
        if not self.word_count:
            return "no words yet"
        return f"word {self.word_index + 1} of {self.word_count}, line {self.line + 1}"


@dataclass(frozen=True)
class ReadingEvent:
    """Something changed; ``state`` is the snapshot after the change."""

    kind: EventKind
    state: ReadingState
    detail: str = ""  # e.g. the spelled letters, or what limit was reached


Listener = Callable[[ReadingEvent], None]


@dataclass(frozen=True)
class ReadingSettings:
    """What a profile sets on the backend."""

    mode: ReadingMode
    speed_wpm: int
    intensity_ma: float
    limit_ma: float
    profile: str
    # What the glove and speech take from the profile too (None: keep the current value).
    ceiling_ma: float | None = None  # the clinician's ceiling (limit_ma is at most this)
    max_session_minutes: int | None = None
    phase_width_us: int | None = None
    pulse_rate_hz: float | None = None
    speech_rate_wpm: int | None = None
    speech_volume: float | None = None
    speech_voice: str | None = None
    electrode_gains: tuple[float, ...] | None = None  # one per electrode, 0-1 (None: all 1)
    braille_grade: int | None = None  # None: keep the grade and code the page has
    braille_code: str | None = None


@runtime_checkable
class ReadingBackend(Protocol):
    """What the TUI and the plain mode need from the reading pipeline."""

    def state(self) -> ReadingState:
        """The current snapshot."""
        ...

    def subscribe(self, listener: Listener) -> Callable[[], None]:
        """Call ``listener`` on every change; returns the function that unsubscribes."""
        ...

    def load(self) -> None:
        """Prepare the page (OCR, camera start). Blocks: run it in a worker."""
        ...

    def run(self, stop: threading.Event) -> None:
        """Present words until ``stop`` is set. Blocks: run it in a worker."""
        ...

    def start(self) -> None:
        """Start (or restart after an emergency stop or the end of the page) reading."""
        ...

    def pause(self) -> None: ...

    def resume(self) -> None: ...

    def repeat(self) -> None:
        """Present the current word again."""
        ...

    def spell(self) -> None:
        """Present the current word letter by letter."""
        ...

    def next(self) -> None: ...

    def previous(self) -> None: ...

    def next_line(self) -> None: ...

    def set_mode(self, mode: ReadingMode) -> None: ...

    def set_speed(self, speed_wpm: int) -> None: ...

    def stronger(self) -> None:
        """One intensity step up, never above the limit."""
        ...

    def weaker(self) -> None: ...

    def set_intensity(self, intensity_ma: float) -> None:
        """Ask for an intensity; it is clamped to 0..limit."""
        ...

    def apply(self, settings: ReadingSettings) -> None:
        """Take a profile's settings (mode, speed, intensity, limit, grade and code)."""
        ...

    def set_braille(self, grade: int, code: str) -> None:
        """Braille grade (1 or 2) and code ("ueb", "ebae"): the page is re-translated at once
        (a BRAILLE event); an unknown grade or code is a LIMIT event, nothing changed."""
        ...

    def emergency_stop(self) -> None:
        """Stimulation off and silence now; returns after the outputs are blank."""
        ...

    def close(self) -> None: ...


_log = logging.getLogger(__name__)


class StatePublisher:
    """The state snapshot and listener list every backend publishes, behind one lock.

    A subclass sets ``_guard`` (a lock, or a Condition whose waiters each change wakes),
    ``_state`` and ``_listeners`` in its constructor.
    """

    _guard: threading.Lock | threading.RLock | threading.Condition
    _state: ReadingState
    _listeners: list[Listener]

    def state(self) -> ReadingState:
        with self._guard:
            return self._state

    def subscribe(self, listener: Listener) -> Callable[[], None]:
        with self._guard:
            self._listeners.append(listener)

        def unsubscribe() -> None:
            with self._guard:
                if listener in self._listeners:
                    self._listeners.remove(listener)

        return unsubscribe

    def _change(self, kind: EventKind, detail: str = "", /, **changes: Any) -> None:
        """Update the state (caller holds no lock), wake waiters and tell listeners."""
        with self._guard:
            self._state = dataclasses.replace(self._state, **changes)
            event = ReadingEvent(kind, self._state, detail)
            listeners = list(self._listeners)
            if isinstance(self._guard, threading.Condition):
                self._guard.notify_all()
        for listener in listeners:
            try:
                listener(event)
            except Exception:  # a broken listener must not stop reading or the other listeners
                _log.exception("reading listener failed on %s", kind)


BRAILLE_GRADES = (1, 2)
BRAILLE_CODES = ("ueb", "ebae")


def braille_problem(grade: int, code: str) -> str | None:
    """Why a grade and code cannot be used, or None."""
    if grade not in BRAILLE_GRADES:
        return f"grade {grade} is not 1 or 2"
    if code.lower() not in BRAILLE_CODES:
        return f"code {code!r} is not UEB or EBAE"
    return None


#: ``ReadingState.question`` while a guided calibration waits for yes/no answers.
CALIBRATION_QUESTION = "calibration"
CALIBRATION_BUSY = "not during the guided calibration: answer yes or no, Escape cancels it"


class AnswerSink(Protocol):
    """Where the backend hands a calibration's answers (and "stop" on an emergency stop)."""

    def put(self, text: str, via: str = "key") -> None: ...


class CalibrationUnavailable(Exception):
    """This backend cannot run a calibration now (no glove, or one is running already)."""


class CalibrationHost(StatePublisher):
    """The guided calibration's side of a backend: one run at a time, reading held meanwhile.

    A subclass gives :meth:`_calibration_stimulator` (the glove through its driver, or the demo's
    braille output); :meth:`calibrating` wraps it so that while the run lasts the state says so
    (``question == "calibration"``), reading and intensity commands are refused, answers from
    the keys or the voice go to the run (:meth:`answer_calibration`), and an emergency stop
    ends it (:meth:`_abort_calibration`, called by the subclass's ``emergency_stop``).
    """

    _calibration: AnswerSink | None = None

    @contextmanager
    def calibrating(
        self,
        ceiling_ma: float,
        answers: AnswerSink,
        phase_width_us: int | None = None,
        pulse_rate_hz: float | None = None,
    ) -> Iterator[Stimulator]:
        """Hold reading and lend the glove to one calibration run; yields its stimulator."""
        with self._guard:
            if self._calibration is not None:
                raise CalibrationUnavailable("a guided calibration is running already")
            self._calibration = answers
        try:
            with self._calibration_stimulator(ceiling_ma, phase_width_us, pulse_rate_hz) as stim:
                self._change(
                    EventKind.STATUS,
                    "calibration started",
                    question=CALIBRATION_QUESTION,
                    playing=False,
                    stimulation_on=True,
                    tracking=Tracking.PAUSED,
                )
                yield stim
        finally:
            with self._guard:
                self._calibration = None
            self._change(EventKind.STATUS, "calibration over", question="")

    def _calibration_stimulator(
        self, ceiling_ma: float, phase_width_us: int | None, pulse_rate_hz: float | None
    ) -> AbstractContextManager[Stimulator]:
        raise CalibrationUnavailable("this backend has no glove to calibrate on")

    def answer_calibration(self, text: str, via: str = "key") -> bool:
        """An answer ("yes", "no", "stop") for the running calibration; False when none runs."""
        sink = self._calibration
        if sink is None:
            return False
        sink.put(text, via)
        return True

    def _abort_calibration(self, via: str) -> None:
        sink = self._calibration
        if sink is not None:
            sink.put("stop", via)

    def _refused_while_calibrating(self) -> bool:
        """True (and the user told why) when a reading command comes during a calibration."""
        if self._calibration is None:
            return False
        self._change(EventKind.LIMIT, CALIBRATION_BUSY)
        return True
