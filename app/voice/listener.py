"""The voice listener: a thread that hears the microphone and delivers commands.

Modes: push-to-talk (the default: :meth:`VoiceListener.push_to_talk` opens a window for the next
utterance; terminals send no key-up, so a press means "listen now", and :meth:`release` ends the
utterance early where a host does see the key go up) and always-listening (every utterance the
voice activity detector finds is a candidate command).

"stop" is always active: in either mode, with or without the key, and while the app is speaking.
It is delivered first (``on_command`` before anything else), then the speech output is silenced
and the confirmation spoken. While the app speaks, every other command is ignored: the microphone
hears the app's own voice, and its echo must not steer it.
Answers ("yes", "no", "cancel") are listened for only while :meth:`VoiceListener.expect_answer`
says a question waits; otherwise they are not in the search at all (see the recogniser).
No Textual here; the TUI passes callbacks that post its messages.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from app.voice.commands import Answer, IntensityLevel, VoiceAction, is_complete
from app.voice.endpoint import Endpointer, Event, SpeechContinues, SpeechPaused, SpeechStarted
from app.voice.health import InputHealth, Notice
from app.voice.recognizer import CommandRecognizer, Decision, Heard, utterance_audio
from drivers.audio_in import AudioSource, SampleRateChanged
from drivers.speech.base import SpeechOutput

log = logging.getLogger(__name__)

CommandCallback = Callable[[Heard], None]
# Levels 1-10 span the reader's range from threshold to comfort maximum; asking for more than
# its middle is confirmed by a spoken "yes" first (a misheard "eight" must not jump there).
CONFIRM_ABOVE_LEVEL = 5


@dataclass(frozen=True)
class DecodeTiming:
    """When the decode behind a delivered command ran (monotonic s) and its CPU time here.

    ``cpu_ms`` is this process's thread CPU time: with a recogniser in another process
    (:class:`app.voice.process.ProcessRecognizer`) it is only the waiting on the pipe.
    """

    started_at: float
    finished_at: float
    cpu_ms: float


def _timed(
    decode: Callable[[np.ndarray, bool], Decision], audio: np.ndarray, answers: bool
) -> tuple[Decision, DecodeTiming]:
    started, cpu = time.monotonic(), time.thread_time()
    decision = decode(audio, answers)
    timing = DecodeTiming(started, time.monotonic(), (time.thread_time() - cpu) * 1000)
    return decision, timing


class VoiceListener:
    """Hears an :class:`AudioSource` on its own thread and calls ``on_command`` per command."""

    def __init__(
        self,
        source: AudioSource,
        on_command: CommandCallback,
        speech: SpeechOutput | None = None,
        always_listening: bool = False,
        confirm: bool = True,
        recognizer: CommandRecognizer | None = None,
        endpointer: Endpointer | None = None,
        window_s: float = 5.0,
        complete_hangover_s: float = 0.07,
        retry_s: float = 1.0,
        confirm_above_level: int | None = CONFIRM_ABOVE_LEVEL,
        confirm_window_s: float = 6.0,
    ) -> None:
        self.source = source
        self.on_command = on_command
        self.speech = speech
        self.always_listening = always_listening
        self.confirm = confirm
        self.recognizer = recognizer or CommandRecognizer()
        self.endpointer = endpointer or Endpointer()
        self.window_s = window_s
        self.heard: list[Heard] = []  # every command delivered, for logs and tests
        self.ignored: list[Heard] = []  # recognised but not acted on (echo, key not pressed)
        self.delivered_at: list[float] = []  # monotonic time of each on_command call
        self.decode_timings: list[DecodeTiming] = []  # the decode behind each delivered command
        self.answers_expected = False
        self._window_until = 0.0
        self._cut = threading.Event()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        # Decoding starts at a pause, on this worker, while the end-of-speech hang-over runs;
        # when the pause turns out to be the end, the answer is (nearly) ready.
        self._decoder_pool = ThreadPoolExecutor(1, thread_name_prefix="voice-decode")
        self._speculation: tuple[int, Future[tuple[Decision, DecodeTiming]]] | None = None
        # a pause this long ends the utterance when the decode at the pause is a complete
        # command ("stop", "next", "five"); anything else waits for the endpointer's hang-over,
        # so "go ... up" and "braille ... and audio" are not cut after their first word
        self.complete_hangover_s = complete_hangover_s
        self._judged = False  # the current speculation was already checked for an early end
        self.health = InputHealth()
        self.retry_s = retry_s
        self.notices: list[str] = []  # every spoken notice about the microphone, in order
        # a spoken level above the middle of the comfort range waits for a spoken "yes"
        self.confirm_above_level = confirm_above_level
        self.confirm_window_s = confirm_window_s
        self._awaiting: tuple[Heard, float] | None = None  # the level asked for, and until when
        self.prompts: list[str] = []  # questions and refusals spoken by the listener

    # control (any thread)

    def start(self) -> None:
        if self._thread is not None:
            return
        self.source.start()
        self._thread = threading.Thread(target=self._run, name="voice-listener", daemon=True)
        self._thread.start()

    def close(self, timeout_s: float = 2.0) -> None:
        self._stop.set()
        self.source.close()
        if self._thread is not None:
            self._thread.join(timeout_s)
            self._thread = None
        self._decoder_pool.shutdown(wait=False, cancel_futures=True)

    def push_to_talk(self) -> None:
        """Listen for commands from now for ``window_s`` seconds (the next utterance)."""
        self._window_until = time.monotonic() + self.window_s
        if self.speech is not None and self.confirm:
            self.speech.stop()  # the user wants to talk: do not talk over them

    def release(self) -> None:
        """End the utterance being spoken now (a push-to-talk key released)."""
        self._cut.set()

    def set_always_listening(self, on: bool) -> None:
        self.always_listening = on

    def expect_answer(self, on: bool = True) -> None:
        """A yes/no question waits (on) or is answered (off): "yes", "no", "cancel" are heard."""
        self.answers_expected = on

    @property
    def window_open(self) -> bool:
        return self.always_listening or time.monotonic() < self._window_until

    def join(self, timeout_s: float | None = None) -> None:
        """Wait until a finite source (a recording) has been heard to its end."""
        if self._thread is not None:
            self._thread.join(timeout_s)

    # the thread

    def _read(self) -> np.ndarray | None:
        """The next block, or None; a failing device is reopened every ``retry_s`` until back."""
        try:
            block = self.source.read(0.1)
        except SampleRateChanged as exc:
            # the audio since the change is garbage: said once, nothing half-heard decoded,
            # the stream reopened at the new rate (a failing reopen is a lost device, below)
            log.warning("%s", exc)
            self._notify(self.health.rate_changed())
            self._events(self.endpointer.cut())
            try:
                self.source.close()
                self.source.start()
                return None
            except Exception:
                return self._reopen_lost()
        except Exception:  # PortAudio raises its own errors when a device goes away
            return self._reopen_lost()
        return self._checked(block)

    def _reopen_lost(self) -> np.ndarray | None:
        """The device failed: said once, then reopened every ``retry_s`` until it is back."""
        log.warning("microphone failed", exc_info=True)
        self._notify(self.health.lost())
        self._events(self.endpointer.cut())  # nothing half-heard is decoded later
        while not self._stop.wait(self.retry_s):
            try:
                self.source.close()
                self.source.start()
                block = self.source.read(0.1)
            except Exception:
                log.debug("microphone still missing", exc_info=True)
                continue
            break
        else:
            return None
        return self._checked(block)

    def _checked(self, block: np.ndarray | None) -> np.ndarray | None:
        """The block as the decoder may hear it: silence while the input is garbage."""
        if block is not None:
            self._notify(self.health.push(block))
            if self.health.garbage(block):
                # muted, clipping or just back: heard as silence, so nothing is decoded from it
                block = np.zeros(len(block), np.int16)
        return block

    def _notify(self, notice: Notice | None) -> None:
        if notice is None:
            return
        self.notices.append(notice.spoken)
        if self.speech is not None:
            self.speech.speak(notice.spoken, interrupt=False)

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                block = self._read()
                if block is None:
                    if self.source.finished:
                        self._events(self.endpointer.flush())
                        return
                    continue
                self._events(self.endpointer.push(block))
                self._confirmation_expired()
                self._end_early()
                if self._cut.is_set():
                    self._cut.clear()
                    self._events(self.endpointer.cut())
        except Exception:  # the listener must never take the app down; it logs and stops
            log.exception("voice listener stopped")

    def _end_early(self) -> None:
        """End the utterance at its pause now if the decode there is a complete command.

        Waits for the speculative decode (started 40 ms into the pause, so it is nearly done):
        the choice depends only on what was decoded and how long the pause is, not on timing.
        """
        ep = self.endpointer
        if self._speculation is None or self._judged or ep.silence_s < self.complete_hangover_s:
            return
        self._judged = True
        future = self._speculation[1]
        if future.cancelled():  # closing
            return
        decision, _ = future.result()
        if decision.action is not None and decision.text and is_complete(decision.text):
            self._events(ep.end_pause())

    def _events(self, events: list[Event]) -> None:
        rec = self.recognizer
        for event in events:
            if isinstance(event, SpeechContinues):
                continue
            if isinstance(event, SpeechStarted):
                if self._speculation is not None:
                    self._speculation[1].cancel()
                self._speculation = None
            elif isinstance(event, SpeechPaused):
                # a newer pause makes the older guess useless; drop it if it has not started,
                # or a phrase with pauses inside queues decodes behind each other
                if self._speculation is not None:
                    self._speculation[1].cancel()
                audio = event.audio
                job = self._decoder_pool.submit(_timed, rec.decode, audio, self._answers_now)
                self._speculation = (len(audio), job)
                self._judged = False
            else:
                utt = event.utterance
                speculation, self._speculation = self._speculation, None
                if not utt.samples:
                    continue
                audio = utterance_audio(event)
                if speculation is not None and speculation[0] == len(audio):
                    decision, timing = speculation[1].result()
                else:  # speech resumed after the pause, or the utterance was cut
                    decision, timing = _timed(rec.decode, audio, self._answers_now)
                if decision.action is None or decision.text is None:
                    continue
                heard = Heard(
                    decision.text, decision.action, utt.start_s, utt.end_s, decision.margin
                )
                self._deliver(heard, timing)

    def _speaking(self) -> bool:
        return self.speech is not None and not self.speech.wait(0)

    def needs_confirmation(self, action: VoiceAction) -> bool:
        """Whether an action waits for a spoken "yes": a level above the comfort middle."""
        limit = self.confirm_above_level
        return limit is not None and isinstance(action, IntensityLevel) and action.level > limit

    def _confirmation_expired(self) -> None:
        if self._awaiting is not None and time.monotonic() > self._awaiting[1]:
            self._end_confirmation()

    @property
    def _answers_now(self) -> bool:
        """Answers are listened for while a front end's question or a confirmation waits."""
        return self.answers_expected or self._awaiting is not None

    def _end_confirmation(self) -> Heard:
        assert self._awaiting is not None
        heard, self._awaiting = self._awaiting[0], None
        return heard

    def _deliver(self, heard: Heard, timing: DecodeTiming) -> None:
        action = heard.action
        if not action.priority and (self._speaking() or not self.window_open):
            self.ignored.append(heard)
            return
        if self._awaiting is not None:
            asked = self._end_confirmation()
            if isinstance(action, Answer):
                if not action.yes:
                    self._say("Unchanged.")
                    return
                heard = asked  # confirmed: the level asked for goes through now
                action = heard.action
        elif self.needs_confirmation(action):
            self._awaiting = (heard, time.monotonic() + self.confirm_window_s)
            self._say(f"Level {action.level}, confirm?")  # type: ignore[attr-defined]
            return
        if not self.always_listening:
            self._window_until = 0.0  # one utterance per press
        self.heard.append(heard)
        self.delivered_at.append(time.monotonic())
        self.decode_timings.append(timing)
        self.on_command(heard)  # first: an emergency stop reaches the glove before anything
        if self.speech is not None:
            if action.priority:
                self.speech.stop()
            if self.confirm:
                self._confirm(action)

    def _say(self, text: str) -> None:
        self.prompts.append(text)
        if self.speech is not None:
            self.speech.speak(text, interrupt=True)

    def _confirm(self, action: VoiceAction) -> None:
        text = action.spoken()
        if text and self.speech is not None:
            self.speech.speak(text, interrupt=True)
