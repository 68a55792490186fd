"""What calibration and the recognition test need from the glove, and how answers come in.

The glove driver (or its simulator) satisfies :class:`Stimulator`; keyboard and voice answers come
through :class:`AnswerSource`. Both are Protocols so this package needs no driver import.
"""

from __future__ import annotations

import queue
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol


class Stimulator(Protocol):
    def set_intensity_ma(self, intensity_ma: float, electrode: int | None = None) -> None:
        """Set the stimulation current (all electrodes, or one)."""

    def present_cell(self, cell: int, duration_s: float) -> None:
        """Raise a braille cell's dots for ``duration_s`` (returns when it is over)."""

    def stop(self) -> None:
        """Stop all stimulation now."""


@dataclass(frozen=True)
class Answer:
    text: str  # what was typed or said, normalised to lower case
    via: str  # "key" or "voice"
    response_s: float  # from the question (or the stimulus end) to the answer


class AnswerSource(Protocol):
    def ask(self, prompt: str, choices: Sequence[str] | None = None) -> Answer:
        """Ask and wait for one answer (a choice, or free text when ``choices`` is None)."""


STOP_WORDS = ("stop", "escape", "quit")


class KeyboardAnswers:
    """Answers read from a line source (the TUI's input, or stdin), prompt spoken first."""

    def __init__(
        self,
        read_line: Callable[[], str],
        speak: Callable[[str], object] | None = None,
        clock: Callable[[], float] = time.monotonic,
        via: str = "key",
    ) -> None:
        self._read = read_line
        self._speak = speak
        self._clock = clock
        self._via = via
        # Keys a blind user can find without looking. No default answer: a stray Enter must not
        # say "comfortable" and raise the current.
        self.aliases = {"y": "yes", "n": "no", "j": "yes", "q": "stop", "escape": "stop"}

    def ask(self, prompt: str, choices: Sequence[str] | None = None) -> Answer:
        if self._speak is not None:
            self._speak(prompt)
        t0 = self._clock()
        while True:
            raw = self._read().strip().lower()
            text = self.aliases.get(raw, raw) if choices is not None else raw
            if choices is None or text in choices or text in STOP_WORDS:
                return Answer(text, self._via, self._clock() - t0)
            if self._speak is not None:
                self._speak("Please answer " + " or ".join(choices) + ".")


def voice_answers(
    listen: Callable[[], str],
    speak: Callable[[str], object] | None = None,
    clock: Callable[[], float] = time.monotonic,
) -> KeyboardAnswers:
    """Answers from a speech recogniser's phrases ("yes", "no", "stop", a letter...)."""
    source = KeyboardAnswers(listen, speak, clock, via="voice")
    source.aliases.update({"yeah": "yes", "yep": "yes", "nope": "no"})
    return source


class QueuedAnswers:
    """Answers pushed in by another thread: the TUI's key handler or the voice recogniser.

    Run calibration or the recognition test in a worker thread with this as its answer source;
    the UI calls :meth:`put` for each key or phrase. ``ask`` waits at most ``timeout_s`` and
    then answers "stop", so an unattended run ends (and stimulation with it).
    """

    def __init__(
        self,
        speak: Callable[[str], object] | None = None,
        timeout_s: float = 120.0,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self._answers: queue.Queue[tuple[str, str]] = queue.Queue()
        self._speak = speak
        self.timeout_s = timeout_s
        self._clock = clock
        self._keys = KeyboardAnswers(lambda: "", None, clock)  # for its aliases only

    def put(self, text: str, via: str = "key") -> None:
        self._answers.put((text, via))

    def ask(self, prompt: str, choices: Sequence[str] | None = None) -> Answer:
        while True:  # answers given before the question are stale
            try:
                self._answers.get_nowait()
            except queue.Empty:
                break
        if self._speak is not None:
            self._speak(prompt)
        t0 = self._clock()
        while True:
            remaining = self.timeout_s - (self._clock() - t0)
            try:
                raw, via = self._answers.get(timeout=max(0.0, remaining))
            except queue.Empty:
                return Answer("stop", "timeout", self._clock() - t0)
            text = raw.strip().lower()
            if choices is not None:
                text = self._keys.aliases.get(text, text)
            if choices is None or text in choices or text in STOP_WORDS:
                return Answer(text, via, self._clock() - t0)
            if self._speak is not None:
                self._speak("Please answer " + " or ".join(choices) + ".")
