"""What the app says about a change, shared by the TUI's self-voicing and the plain mode."""

from __future__ import annotations

import re

from app.reading.backend import EventKind, ReadingEvent, ReadingState, Tracking

#: Changes nobody pressed a key for: queued rather than cutting off what is being said.
NEWS = frozenset({EventKind.LOADED, EventKind.ERROR, EventKind.END, EventKind.TRACKING})

NO_COMMAND = "no command; F1 lists the keys"


_BAR = re.compile(r"\s*\[[#.]+\]")
_MA = re.compile(r"(\d) mA\b")


def speakable(text: str) -> str:
    """Screen text as it should be heard: no bar drawings, units in words."""
    return _MA.sub(r"\1 milliamps", _BAR.sub("", text))


def milliamps(value: float) -> str:
    return f"{value:g} milliamps"


def intensity_phrase(state: ReadingState) -> str:
    return f"intensity {milliamps(state.intensity_ma)}"


def speed_phrase(state: ReadingState) -> str:
    return f"speed {state.speed_wpm} words per minute"


def braille_phrase(state: ReadingState) -> str:
    return f"braille grade {state.braille_grade} {state.braille_code.upper()}"


def plural(n: int, one: str, many: str | None = None) -> str:
    """ "1 profile", "3 profiles"."""
    return f"{n} {one if n == 1 else (many or one + 's')}"


def reading_state_word(state: ReadingState) -> str:
    """Reading, paused, stopped or lost, as F6 and ``where`` say it."""
    if state.question == "calibration":
        return "guided calibration running"
    if not state.stimulation_on:
        return "stopped, stimulation off, P reads again"
    if state.tracking is Tracking.LOST:
        return "lost the line"
    if state.tracking is Tracking.FAILED:
        return "the page could not be read"
    if not state.loaded:
        return "loading the page"
    if state.playing:
        return "reading"
    if state.tracking is Tracking.END:
        return "end of page"
    return "paused"


def position_phrase(state: ReadingState) -> str:
    """Word and line: "word 13 of 60, 'dog', line 2"."""
    if not state.word_count:
        return "no words yet"
    word = f" {state.word!r}" if state.word else ""
    return f"word {state.word_index + 1} of {state.word_count}{word}, line {state.line + 1}"


def where_phrase(state: ReadingState) -> str:
    """F6's state part: reading/paused/stopped/lost, then the word and the line."""
    return f"{reading_state_word(state)}, {position_phrase(state)}"


def key_name(key: str) -> str:
    """A Textual key name as it is said: "z" -> "Z", "f7" -> "F7", "ctrl+a" -> "Control A"."""
    parts = key.split("+")
    said = []
    for part in parts:
        if part == "ctrl":
            said.append("Control")
        elif part in ("shift", "alt", "meta"):
            said.append(part.capitalize())
        elif len(part) == 1 or (part.startswith("f") and part[1:].isdigit()):
            said.append(part.upper())
        else:
            said.append(part.replace("_", " ").capitalize())
    return " ".join(said)


def status_phrase(state: ReadingState) -> str:
    """The state in one sentence (the plain mode's ``status`` and the Reading screen's summary)."""
    stim = "" if state.stimulation_on else ", stimulation off"
    word = f", word {state.word!r}" if state.word else ""
    calibrating = "guided calibration running, " if state.question == "calibration" else ""
    return (
        f"{calibrating}{state.tracking.value}{stim}{word}, {state.position_label}, "
        f"mode {state.mode.value}, "
        f"{intensity_phrase(state)} of at most {milliamps(state.limit_ma)}, {speed_phrase(state)}"
        f", {braille_phrase(state)}"
        + (
            f", {milliamps(state.flowing_ma)} measured on the glove"
            if state.flowing_ma is not None and state.stimulation_on
            else ""
        )
    )


def event_phrase(event: ReadingEvent) -> str | None:
    """The announcement for a change, or None when the change speaks for itself (a word)."""
    st = event.state
    kind = event.kind
    if kind is EventKind.INTENSITY:
        return intensity_phrase(st) + (f", {event.detail}" if event.detail else "")
    if kind is EventKind.SPEED:
        # A clamped request says so: "speed 400 words per minute, the most".
        extra = event.detail if event.detail in ("the most", "the least") else ""
        return speed_phrase(st) + (f", {extra}" if extra else "")
    if kind is EventKind.BRAILLE:
        return braille_phrase(st)
    if kind is EventKind.MODE:
        return f"mode {st.mode.value}"
    if kind is EventKind.PLAYING:
        return "reading"
    if kind is EventKind.PAUSED:
        return "paused"
    if kind is EventKind.END:
        return "end of page"
    if kind is EventKind.STOPPED:
        return "emergency stop, stimulation off. Press P to read again"
    if kind is EventKind.LIMIT:
        return f"limit: {event.detail}"
    if kind is EventKind.PROFILE:
        return (
            f"profile {st.profile}: mode {st.mode.value}, {speed_phrase(st)}, "
            f"{intensity_phrase(st)}, {braille_phrase(st)}"
        )
    if kind is EventKind.LOADED:
        if not st.word_count:
            return "the page has no words"
        return f"page ready, {st.word_count} words"
    if kind is EventKind.TRACKING:
        # Brief: the state alone ("drifting above the line"), or why the reading stopped.
        return st.tracking.value + (f": {event.detail}" if event.detail else "")
    if kind is EventKind.ERROR:
        return f"error: {event.detail}"
    return None  # WORD and SPELL: the word itself is presented (braille or speech)
