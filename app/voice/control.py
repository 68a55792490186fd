"""Voice control of the reading backend: the voice listener's commands as the keys' actions.

"stop" is always active (the listener delivers it in every mode, even while the app speaks) and
goes straight to the backend's emergency stop from the listener's thread. Every other command
does what its key does. Push-to-talk opens a window for the next command (F8, or ``talk`` in the
plain mode); with no microphone, voice control says so once and the app works by keyboard.

The listener does not take a command other than "stop" while the app is speaking (so that it
never acts on its own voice), so push-to-talk during reading aloud holds the reading: it pauses
until the command has been acted on, or until the window closes with nothing heard, then reads
on (unless the command was pause or stop). While a guided calibration waits, the listener is
told that yes/no answers are expected (they are out of its search otherwise).
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from typing import Protocol, cast

import numpy as np

from app.reading.backend import CALIBRATION_QUESTION, ReadingBackend, ReadingEvent, ReadingMode
from app.voice import commands as vc
from app.voice.listener import VoiceListener
from app.voice.process import ProcessRecognizer
from app.voice.recognizer import CommandRecognizer, Decision, Heard
from drivers.audio_in import AudioSource, NullSource, open_source
from drivers.speech.base import SpeechOutput

log = logging.getLogger(__name__)

NO_MICROPHONE = "No microphone found: voice control is off. Every command works from the keyboard."
SPEED_STEP_WPM = 10


def act_on(backend: ReadingBackend, action: vc.VoiceAction, via: str = "voice") -> bool:
    """Do what a voice command asks, as its key would; False for one with nothing to do here."""
    st = backend.state()
    if isinstance(action, vc.EmergencyStop):
        stop = backend.emergency_stop
        try:
            stop(source="voice")  # type: ignore[call-arg]
        except TypeError:  # a backend whose stop takes no source
            stop()
    elif isinstance(action, vc.Resume):
        backend.start()
    elif isinstance(action, vc.Pause):
        backend.pause()
    elif isinstance(action, vc.IntensityStep):
        (backend.stronger if action.step > 0 else backend.weaker)()
    elif isinstance(action, vc.IntensityLevel):
        answer = getattr(backend, "answer_comfort", None)
        if (
            st.question == "comfort"
            and action.level <= 5
            and callable(answer)
            and answer(str(action.level), via)
        ):
            return True  # 1-5 answer the comfort question while it waits
        backend.set_intensity(st.limit_ma * action.level / 10)
    elif isinstance(action, vc.SpeedStep):
        backend.set_speed(st.speed_wpm + SPEED_STEP_WPM * action.step)
    elif isinstance(action, vc.SetOutputMode):
        backend.set_mode(ReadingMode(action.mode))
    elif isinstance(action, vc.Repeat):
        backend.repeat()
    elif isinstance(action, vc.Spell):
        backend.spell()
    elif isinstance(action, vc.Navigate):
        moves: dict[str, Callable[[], None]] = {
            "next": backend.next,
            "right": backend.next,
            "back": backend.previous,
            "left": backend.previous,
            "front": backend.repeat,
        }
        move = moves.get(action.direction)
        if move is None:
            return False
        move()
    elif isinstance(action, vc.Answer):
        # Only the guided calibration asks yes/no questions (the backend hands it the answer).
        answer_calibration = getattr(backend, "answer_calibration", None)
        return bool(
            callable(answer_calibration) and answer_calibration("yes" if action.yes else "no", via)
        )
    else:
        return False
    return True


class Recognizer(Protocol):
    def decode(self, samples: np.ndarray, answers: bool = False) -> Decision: ...


def prepare_voice(enabled: bool = True) -> tuple[AudioSource, Recognizer | None]:
    """The microphone, and a recogniser (in its own process) when there is one to hear.

    The recogniser runs in a child process (:mod:`app.voice.process`): pocketsphinx holds
    Python's interpreter lock while it loads and decodes, longer than the glove board's 100 ms
    watchdog, whose heartbeat is a Python thread in this process.
    """
    source: AudioSource = open_source() if enabled else NullSource()
    if isinstance(source, NullSource):
        return source, None
    return source, ProcessRecognizer(start_now=False)  # started when voice control is


class VoiceControl:
    """The voice listener hooked to a backend, started in the background.

    Give it the recogniser :func:`prepare_voice` made (in its own process); without one the
    listener loads pocketsphinx in this process, which is only safe with no glove armed.
    """

    def __init__(
        self,
        backend: ReadingBackend,
        speech: SpeechOutput,
        source: AudioSource | None = None,
        always_listening: bool = False,
        recognizer: Recognizer | None = None,
        listener_factory: Callable[..., VoiceListener] = VoiceListener,
    ) -> None:
        self.backend = backend
        self.speech = speech
        self.notify: Callable[[str], None] = lambda _text: None
        self.source = source
        self.always_listening = always_listening
        self.recognizer = recognizer
        self.listener: VoiceListener | None = None
        self.available = True
        self._factory = listener_factory
        self._ready = threading.Event()
        self._closed = False
        self._lock = threading.Lock()
        self._held = False  # push-to-talk paused the reading; resume it after the command
        self._hold_timer: threading.Timer | None = None
        self._unsubscribe: Callable[[], None] | None = None

    def start(
        self, notify: Callable[[str], None], decoder_after: threading.Event | None = None
    ) -> None:
        """Find the microphone and start listening, in the background.

        No microphone is said at once (``notify``). The decoder's child starts once
        ``decoder_after`` is set (the app sets it when the page's OCR child is gone, so the
        two never take memory together); at once without it.
        """
        self.notify = notify
        threading.Thread(
            target=self._open, args=(decoder_after,), name="voice-open", daemon=True
        ).start()

    def _open(self, decoder_after: threading.Event | None = None) -> None:
        try:
            source = self.source or open_source()
            if isinstance(source, NullSource):
                self.available = False
                self.notify(NO_MICROPHONE)  # at once: no decoder is started for nothing
                return
            if decoder_after is not None:
                while not decoder_after.wait(0.2):
                    if self._closed:
                        source.close()
                        return
            start = getattr(self.recognizer, "start", None)
            if start is not None and not self._closed:  # a decoder's child: it loads meanwhile
                start()
            listener = self._factory(
                source,
                self._on_command,
                speech=self.speech,
                always_listening=self.always_listening,
                # The listener only calls decode(): a ProcessRecognizer stands in for it.
                recognizer=cast("CommandRecognizer | None", self.recognizer),
            )
            with self._lock:
                if self._closed:
                    source.close()
                    return
                self.listener = listener
                self._unsubscribe = self.backend.subscribe(self._on_state)
            self._expect_answers(self.backend.state().question)
            listener.start()
        except Exception as exc:  # voice is an extra: the keyboard still does everything
            log.exception("voice control could not start")
            self.available = False
            self.notify(f"Voice control is off: {exc}")
        finally:
            self._ready.set()

    def wait_ready(self, timeout_s: float = 10.0) -> bool:
        return self._ready.wait(timeout_s)

    def _on_command(self, heard: Heard) -> None:
        act_on(self.backend, heard.action)
        self._release_hold(heard.action)

    def _on_state(self, event: ReadingEvent) -> None:
        self._expect_answers(event.state.question)
        st = event.state
        if self._held and (st.playing or not st.stimulation_on):
            # reading was resumed (a key) or stopped meanwhile: nothing is held any more
            with self._lock:
                self._held = False

    def _expect_answers(self, question: str) -> None:
        listener = self.listener
        want = question == CALIBRATION_QUESTION
        if listener is not None and listener.answers_expected != want:
            listener.expect_answer(want)

    def push_to_talk(self) -> str | None:
        """Listen for the next command; returns what to tell the user when it cannot."""
        if not self._ready.is_set():
            return "voice control is still starting"
        listener = self.listener
        if not self.available or listener is None:
            return NO_MICROPHONE
        self._hold_reading(listener.window_s)
        listener.push_to_talk()
        return None

    def _hold_reading(self, window_s: float) -> None:
        """Pause reading aloud while the user speaks, for at most the listening window."""
        st = self.backend.state()
        if not st.playing or st.mode is ReadingMode.BRAILLE:
            return  # braille alone does not talk over the user
        self.backend.pause()
        timer = threading.Timer(window_s + 0.5, self._release_hold)
        timer.daemon = True
        with self._lock:
            old, self._hold_timer, self._held = self._hold_timer, timer, True
        if old is not None:
            old.cancel()
        timer.start()

    def _release_hold(self, action: vc.VoiceAction | None = None) -> None:
        """Read on after a held push-to-talk, unless the command itself stopped the reading."""
        with self._lock:
            held, self._held = self._held, False
            timer, self._hold_timer = self._hold_timer, None
        if timer is not None:
            timer.cancel()
        if not held or isinstance(action, (vc.Pause, vc.EmergencyStop, vc.Resume)):
            return
        st = self.backend.state()
        if st.stimulation_on and not st.playing and st.question != CALIBRATION_QUESTION:
            self.backend.resume()

    def close(self) -> None:
        with self._lock:
            self._closed = True
            listener, self.listener = self.listener, None
            unsubscribe, self._unsubscribe = self._unsubscribe, None
            timer, self._hold_timer = self._hold_timer, None
        if unsubscribe is not None:
            unsubscribe()
        if timer is not None:
            timer.cancel()
        if listener is not None:
            listener.close()
        close = getattr(self.recognizer, "close", None)
        if callable(close):
            close()
