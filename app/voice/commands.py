"""What the user can say, and the action each phrase means, as small dataclasses.

The phrase table is the single source of the vocabulary: the JSGF grammar, the pronunciation
dictionary and the mapping from heard text to an action are all built from it.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, ClassVar


@dataclass(frozen=True)
class VoiceAction:
    """Base of every action a voice command asks for."""

    action: ClassVar[str] = "action"
    confirmation: ClassVar[str] = ""
    priority: ClassVar[bool] = False  # delivered before anything else, even while speaking

    def args(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def spoken(self) -> str:
        """The confirmation the app speaks; never contains a command word that could echo."""
        return self.confirmation


@dataclass(frozen=True)
class EmergencyStop(VoiceAction):
    action: ClassVar[str] = "stop"
    # Deliberately not the word "stop": the listener hears the app's own speech, and its echo
    # must never be taken for a command (the confirmation vocabulary is checked by a test).
    confirmation: ClassVar[str] = "Stimulation off."
    priority: ClassVar[bool] = True


@dataclass(frozen=True)
class Resume(VoiceAction):
    action: ClassVar[str] = "resume"
    confirmation: ClassVar[str] = "Reading."


@dataclass(frozen=True)
class Pause(VoiceAction):
    action: ClassVar[str] = "pause"
    confirmation: ClassVar[str] = "Paused."


@dataclass(frozen=True)
class IntensityStep(VoiceAction):
    """One step stronger (+1) or weaker (-1); the glove driver bounds and ramps it."""

    step: int
    action: ClassVar[str] = "intensity_step"

    def spoken(self) -> str:
        return "Intensity higher." if self.step > 0 else "Intensity lower."


@dataclass(frozen=True)
class IntensityLevel(VoiceAction):
    """An intensity level 1-10 of the user's range (threshold to comfort maximum)."""

    level: int
    action: ClassVar[str] = "intensity_level"

    def spoken(self) -> str:
        return f"Level {self.level}."


@dataclass(frozen=True)
class SpeedStep(VoiceAction):
    step: int
    action: ClassVar[str] = "speed_step"

    def spoken(self) -> str:
        return "Quicker." if self.step > 0 else "More slowly."


@dataclass(frozen=True)
class SetOutputMode(VoiceAction):
    mode: str  # braille, audio, both
    action: ClassVar[str] = "output_mode"

    def spoken(self) -> str:
        return {"braille": "Braille mode.", "audio": "Audio mode.", "both": "Braille and audio."}[
            self.mode
        ]


@dataclass(frozen=True)
class Repeat(VoiceAction):
    action: ClassVar[str] = "repeat"
    confirmation: ClassVar[str] = ""  # the repeated word is the confirmation


@dataclass(frozen=True)
class Spell(VoiceAction):
    action: ClassVar[str] = "spell"


@dataclass(frozen=True)
class Navigate(VoiceAction):
    """Move through the text or the screen: next, back, left, right, front (start of line)."""

    direction: str
    action: ClassVar[str] = "navigate"


@dataclass(frozen=True)
class Answer(VoiceAction):
    yes: bool
    action: ClassVar[str] = "answer"


NUMBER_WORDS = ("one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten")


def _phrases() -> dict[str, VoiceAction]:
    table: dict[str, VoiceAction] = {}

    def add(action: VoiceAction, *phrases: str) -> None:
        for phrase in phrases:
            table[phrase] = action

    add(
        EmergencyStop(),
        "stop",
        "stop stop",
        "stop now",
        "stop it",
        "emergency stop",
        "stop stimulation",
    )
    add(Resume(), "go", "resume", "go on", "go ahead", "start reading", "resume reading")
    add(Pause(), "pause", "pause reading", "wait")
    add(IntensityStep(+1), "up", "stronger", "intensity up", "more intensity", "go up")
    add(IntensityStep(-1), "down", "weaker", "intensity down", "less intensity", "go down")
    add(SpeedStep(+1), "faster", "speed up", "read faster")
    add(SpeedStep(-1), "slower", "slow down", "read slower")
    add(SetOutputMode("braille"), "braille", "braille mode", "braille only")
    add(SetOutputMode("audio"), "audio", "audio mode", "audio only", "speech only")
    add(SetOutputMode("both"), "both", "both modes", "braille and audio")
    add(Repeat(), "repeat", "repeat that", "say again", "again")
    add(Spell(), "spell", "spell it", "spell word", "spell that")
    add(Navigate("next"), "next", "next word", "next line", "go forward", "forward")
    add(Navigate("back"), "back", "go back", "previous", "previous word")
    add(Navigate("left"), "left", "go left", "move left")
    add(Navigate("right"), "right", "go right", "move right")
    add(Navigate("front"), "front", "go to front", "go to start")
    add(Answer(True), "yes", "yes please")
    add(Answer(False), "no", "no thanks", "cancel")
    for level, word in enumerate(NUMBER_WORDS, start=1):
        add(IntensityLevel(level), word, f"level {word}", f"intensity {word}")
    return table  # fmt: skip


PHRASES: dict[str, VoiceAction] = _phrases()


def action_for(text: str) -> VoiceAction | None:
    """The action a heard phrase means, or None for anything outside the vocabulary."""
    return PHRASES.get(" ".join(text.lower().split()))


# A heard command that the decoder also hears for the first word of another phrase: "read
# faster" and "read slower" start with what is often decoded as "repeat" (measured), so "repeat"
# must wait the full pause to see whether "faster" follows.
_HEARD_FOR_PREFIX = {"repeat": "read"}


def is_complete(text: str) -> bool:
    """Whether a heard phrase cannot be the start of a longer phrase that means something else.

    "go" is not complete ("go up", "go back"), nor "braille" ("braille and audio"); "stop",
    "next" and "five" are ("stop now", "next word" mean the same). The listener ends a complete
    command's utterance after a shorter pause.
    """
    phrase = " ".join(text.lower().split())
    action = PHRASES.get(phrase)
    if action is None:
        return False
    prefix = _HEARD_FOR_PREFIX.get(phrase)
    if prefix and any(longer.startswith(prefix + " ") for longer in PHRASES):
        return False
    return all(
        other == action for longer, other in PHRASES.items() if longer.startswith(phrase + " ")
    )


def is_answer(action: VoiceAction | None) -> bool:
    """An answer to a question ("yes", "no thanks", "cancel"): heard only while one is asked."""
    return isinstance(action, Answer)


def phrases(answers: bool) -> list[str]:
    """The phrases one search listens for: every command, and the answers only if asked for.

    While reading, no question is pending and an answer means nothing (the front ends ignore
    it); in the grammar it only competes with real commands. Measured on the shared recordings:
    a "left" of this speaker scored 0.03 behind "yes" and was heard as "yes" (docs/voice.md).
    """
    return sorted(p for p, action in PHRASES.items() if answers or not is_answer(action))


def vocabulary() -> list[str]:
    """Every distinct word of every phrase, sorted."""
    return sorted({w for phrase in PHRASES for w in phrase.split()})
