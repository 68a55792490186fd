"""The guided enrollment: the reader says each command a few times; the takes become templates.

Each prompt is printed and spoken, and recording starts once the prompt has been said (the
microphone must not hear the app). A take is the longest utterance the endpointer finds in what
was recorded; no speech (or less than 0.15 s of it) is asked again, twice at most. At the end
each take is checked against the others (leave-one-out): the reader hears how many of their
takes the templates recognise, so a bad take can be redone at once. Stored with
:class:`profiles.voice_templates.VoiceTemplateStore` (the profile's database, mode 0600).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from app.i18n import _
from app.voice.commands import action_for
from app.voice.endpoint import Endpointer, SpeechEnded
from app.voice.recognizer import utterance_audio
from app.voice.templates import EnrolledRecognizer, Template, TemplateSet, mel_power

# single words, one per action the reader uses most; every one of them can be said alone
ENROLL_PHRASES = (
    "stop", "go", "pause", "up", "down", "faster", "slower", "next", "back", "left", "right",
    "front", "repeat", "spell", "yes", "no",
    "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten",
)  # fmt: skip
TAKES = 3
MIN_FRAMES = 15  # 0.15 s of speech
ATTEMPTS = 3


class EnrollError(Exception):
    """A take could not be had (no speech after every attempt, a missing recording)."""


@dataclass(frozen=True)
class Take:
    phrase: str
    number: int
    audio: np.ndarray  # the utterance, 16 kHz int16
    mel: np.ndarray


def spoken_part(samples: np.ndarray) -> np.ndarray | None:
    """The longest utterance in a recording, as the listener would cut it; None if none."""
    ep = Endpointer()
    events = []
    for i in range(0, len(samples), 320):
        events.extend(ep.push(samples[i : i + 320]))
    events.extend(ep.flush())
    cuts = [utterance_audio(e) for e in events if isinstance(e, SpeechEnded)]
    cuts = [c for c in cuts if len(c)]
    return max(cuts, key=len) if cuts else None


def check_phrases(phrases: Sequence[str]) -> list[str]:
    """The phrases, each a command (raises EnrollError naming the first one that is not)."""
    for phrase in phrases:
        if action_for(phrase) is None:
            raise EnrollError(f"{phrase!r} is not a voice command")
    return list(phrases)


def enroll(
    phrases: Sequence[str],
    record: Callable[[str, int, int], np.ndarray],
    prompt: Callable[[str], None],
    takes: int = TAKES,
) -> list[Take]:
    """Ask for every phrase ``takes`` times; ``record(phrase, take, attempt)`` gives the audio."""
    out = []
    for phrase in check_phrases(phrases):
        for number in range(1, takes + 1):
            prompt(
                _("Say {phrase}. Take {take} of {takes}.").format(
                    phrase=phrase, take=number, takes=takes
                )
            )
            for attempt in range(1, ATTEMPTS + 1):
                cut = spoken_part(record(phrase, number, attempt))
                mel = mel_power(cut) if cut is not None else np.zeros((0, 1))
                if cut is not None and len(mel) >= MIN_FRAMES:
                    out.append(Take(phrase, number, cut, mel))
                    break
                if attempt < ATTEMPTS:
                    prompt(_("Nothing heard. Say {phrase} again.").format(phrase=phrase))
            else:
                raise EnrollError(f"no speech heard for {phrase!r}, take {number}")
    return out


def self_check(takes: Sequence[Take]) -> tuple[int, int]:
    """How many takes the other takes recognise (leave-one-out): (recognised, of)."""
    right = 0
    for take in takes:
        others = TemplateSet(Template(t.phrase, t.mel) for t in takes if t is not take)
        right += others.opinion(take.audio).action == action_for(take.phrase)
    return right, len(takes)


def load_templates(db_path: str | os.PathLike[str], profile_name: str) -> TemplateSet:
    """A profile's enrolled voice as templates (empty if it never enrolled)."""
    from profiles.voice_templates import VoiceTemplateStore

    with VoiceTemplateStore.open(db_path) as store:
        return TemplateSet(Template(t.phrase, t.mel) for t in store.load(profile_name))


def with_enrolled_voice(recognizer: Any, db_path: str | os.PathLike[str], profile_name: str) -> Any:
    """``recognizer`` checked by the profile's enrolled voice, or as it is without one.

    The one place the app decides whether a reader's templates are used (the TUI, plain mode
    and ``fingereye voice --user`` all come here).
    """
    if recognizer is None:
        return None
    templates = load_templates(db_path, profile_name)
    return EnrolledRecognizer(recognizer, templates) if len(templates) else recognizer
