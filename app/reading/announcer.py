"""Self-voicing: announcements spoken through a SpeechOutput on their own thread, by priority.

Rendering speech takes tens of milliseconds, so the UI thread only queues text. Three kinds, as
screen readers (Orca, NVDA) speak them:

- an **answer** to a key (``say``, the default) cuts off whatever answer is playing and replaces
  the answers not yet spoken; the next key's answer cuts it off in turn;
- **more** of an answer (``say(..., kind=MORE)``: the lines of a long list) follows the answer and
  goes with it when the next key is pressed, so a long recital never outlives the user's patience;
- a **notice** nobody asked for (``say(..., kind=NOTICE)``: the page is ready, no microphone, a
  limit) waits until no answer is pending and is never dropped: one cut off by a key's answer
  before it was heard to the end is said again after that answer.

``last_notice`` and ``last_message`` keep what was said last, for the "last message" key.
"""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass

from drivers.speech.base import SpeechOutput

log = logging.getLogger(__name__)

ANSWER = "answer"
MORE = "more"
NOTICE = "notice"


@dataclass
class _Item:
    text: str
    kind: str


class Announcer:
    def __init__(self, speech: SpeechOutput, enabled: bool = True) -> None:
        self.speech = speech
        self.enabled = enabled
        self.said: list[str] = []  # every announcement handed to the speech output, in order
        self.last_message = ""  # the last answer or notice spoken (not "more" lines)
        self.last_notice = ""
        self._cv = threading.Condition()
        self._answers: list[_Item] = []  # an answer and its "more" lines
        self._notices: list[_Item] = []
        self._playing: _Item | None = None
        self._playing_until = 0.0  # monotonic time the utterance playing now ends
        self._busy = False
        self._closed = False
        self._thread = threading.Thread(target=self._loop, name="announcer", daemon=True)
        self._thread.start()

    def say(self, text: str, interrupt: bool = True, kind: str | None = None) -> None:
        """Speak ``text`` soon. ``kind`` is ANSWER (the default; ``interrupt=False`` makes it a
        NOTICE, as before), MORE or NOTICE."""
        if not self.enabled or not text:
            return
        kind = kind or (ANSWER if interrupt else NOTICE)
        cut = False
        with self._cv:
            if kind == NOTICE:
                self._notices.append(_Item(text, kind))
                self.last_notice = text
            elif kind == MORE:
                self._answers.append(_Item(text, kind))
            else:
                self._answers = [_Item(text, kind)]
                self._cut_playing_locked()
                cut = True
            self._cv.notify_all()
        if cut:
            # Cut off what is playing now (an answer of ours, a notice, or a word being read
            # aloud), not after rendering the next.
            self.speech.stop()

    def _cut_playing_locked(self) -> None:
        """An answer arrives: what plays is cut; a notice not heard to the end comes again."""
        playing = self._playing
        if playing is None or time.monotonic() >= self._playing_until:
            return
        if playing.kind == NOTICE:
            self._notices.insert(0, playing)
        self._playing = None

    def silence(self) -> None:
        """Stop the answer playing and drop the answers waiting (notices wait on)."""
        with self._cv:
            self._answers = []
            playing = self._playing
            if playing is not None and playing.kind == NOTICE and not self._heard_locked():
                self._notices.insert(0, playing)
            self._playing = None
        self.speech.stop()

    def _heard_locked(self) -> bool:
        return time.monotonic() >= self._playing_until

    def pending(self) -> list[str]:
        with self._cv:
            return [i.text for i in self._answers + self._notices]

    def idle(self, timeout_s: float = 5.0) -> bool:
        """Wait until every queued announcement has been handed to the speech output."""
        deadline = time.monotonic() + timeout_s
        with self._cv:
            while self._answers or self._notices or self._busy:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return False
                self._cv.wait(remaining)
        return True

    def finish(self, timeout_s: float = 3.0) -> None:
        """Wait until everything queued has been said and heard (before quitting)."""
        deadline = time.monotonic() + timeout_s
        self.idle(timeout_s)
        remaining = deadline - time.monotonic()
        with self._cv:
            until = self._playing_until
        wait_s = min(max(0.0, until - time.monotonic()), max(0.0, remaining))
        if wait_s:
            time.sleep(wait_s)

    def _next_locked(self) -> _Item | None:
        if self._answers:
            return self._answers.pop(0)
        if self._notices:
            return self._notices.pop(0)
        return None

    def _loop(self) -> None:
        while True:
            with self._cv:
                item = self._next_locked()
                while item is None and not self._closed:
                    self._cv.wait()
                    item = self._next_locked()
                if self._closed or item is None:
                    return
                self._busy = True
                self._playing = item
                self._playing_until = float("inf")  # until speak() says how long it lasts
            try:
                # An answer cuts off what plays; a notice or more waits for it to end.
                utterance = self.speech.speak(item.text, interrupt=item.kind == ANSWER)
                self.said.append(item.text)
                if item.kind != MORE:
                    self.last_message = item.text
                with self._cv:
                    if self._playing is item:
                        # speak() returns as playing starts (after the one before, for news).
                        self._playing_until = time.monotonic() + utterance.duration_s
                    if not getattr(utterance, "played", True) and item.kind == NOTICE:
                        self._notices.insert(0, item)  # cut before it began: said again
            except Exception:  # a failing synthesiser must not take the interface down
                log.exception("announcement failed: %r", item.text)
                with self._cv:
                    self._playing_until = 0.0
            finally:
                with self._cv:
                    self._busy = False
                    self._cv.notify_all()
            self._wait_while_playing(item)

    def _wait_while_playing(self, item: _Item) -> None:
        """Hold the next notice until this utterance has been heard (an answer may cut in)."""
        while True:
            with self._cv:
                if self._closed or self._playing is not item or self._answers:
                    return
                left = self._playing_until - time.monotonic()
                if left <= 0:
                    self._playing = None
                    return
                if not self._notices and item.kind != MORE:
                    return  # nothing waits behind it: an answer may still cut and requeue it
                self._cv.wait(min(left, 0.05))

    def close(self) -> None:
        with self._cv:
            self._closed = True
            self._answers = []
            self._notices = []
            self._cv.notify_all()
        self._thread.join(timeout=2.0)
