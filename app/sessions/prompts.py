"""Asking the user during a session: comfort every N minutes, and adverse events at any time.

The app calls :meth:`ComfortPrompter.tick` about once a second. When a rating is due the
question is spoken; the answer (a key 1-5 or a spoken number) comes back through
:meth:`ComfortPrompter.answer` whenever the user gives it, so nothing waits for the user.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

from app.i18n import N_, _
from app.sessions import events as ev
from drivers.speech.base import SpeechOutput

#: Marked for the catalogue (``N_``) and translated when said, in the reader's language.
QUESTION = N_("How comfortable is the stimulation? Press or say 1 to 5; 5 is very comfortable.")
#: Without a microphone nothing hears a spoken answer: the question says only what works.
QUESTION_KEYS = N_("How comfortable is the stimulation? Press 1 to 5; 5 is very comfortable.")
SPOKEN_NUMBERS = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5}
REMIND_AFTER_S = 30.0


def parse_rating(text: str) -> int | None:
    """A rating from a key or a recogniser's phrase: "4", "four" -> 4; anything else None."""
    t = text.strip().lower()
    if t.isdigit() and 1 <= int(t) <= 5:
        return int(t)
    return SPOKEN_NUMBERS.get(t)


@dataclass
class ComfortPrompter:
    interval_s: float
    speech: SpeechOutput
    record: Callable[[ev.Record], object]
    clock: Callable[[], float] = time.monotonic
    last_asked_s: float = field(default=-1.0)
    waiting: bool = False
    _reminded: bool = False
    question: str = QUESTION

    def __post_init__(self) -> None:
        if self.interval_s <= 0:
            raise ValueError("the comfort question needs a positive interval")
        self.last_asked_s = self.clock()

    def tick(self) -> bool:
        """Ask when a rating is due (once, with one reminder); True when it asked now."""
        now = self.clock()
        if self.waiting:
            if not self._reminded and now - self.last_asked_s >= REMIND_AFTER_S:
                self._reminded = True
                self.speech.speak(_(self.question), interrupt=False)
            return False
        if now - self.last_asked_s >= self.interval_s:
            self.last_asked_s = now
            self.waiting = True
            self._reminded = False
            self.speech.speak(_(self.question), interrupt=False)
            return True
        return False

    def answer(self, text: str, via: str = "key") -> ev.ComfortRating | None:
        """Take a key or voice answer; logs and returns the rating, None if it is not 1-5."""
        rating = parse_rating(text)
        if rating is None:
            return None
        r = ev.ComfortRating(rating, via)
        self.record(r)
        self.waiting = False
        self.last_asked_s = self.clock()  # the next question comes a full interval later
        self.speech.speak(_("Comfort {rating} noted.").format(rating=rating), interrupt=False)
        return r


def report_adverse(
    record: Callable[[ev.Record], object],
    kind: str,
    note: str = "",
    emergency_stop: Callable[[], None] | None = None,
) -> ev.AdverseEvent:
    """Log an adverse event; pain also stops stimulation at once (``emergency_stop``)."""
    event = ev.AdverseEvent(kind, note)
    if kind == "pain" and emergency_stop is not None:
        emergency_stop()  # stop first: the record can wait a millisecond, the finger cannot
        record(ev.EmergencyStop("adverse:pain"))
    record(event)
    return event
