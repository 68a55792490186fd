"""What the app says about a change, shared by the TUI's self-voicing and the plain mode."""

from __future__ import annotations

import re

from app.i18n import N_, _
from app.reading.backend import EventKind, ReadingEvent, ReadingMode, ReadingState, Tracking

#: Changes nobody pressed a key for: queued rather than cutting off what is being said.
NEWS = frozenset({EventKind.LOADED, EventKind.ERROR, EventKind.END, EventKind.TRACKING})

NO_COMMAND = N_("no command; F1 lists the keys")
NO_COMMAND_PLAIN = N_("no command; F1 or help lists the keys")


#: The names of modes and tracking states as said (their values are English words).
_SAID = {
    ReadingMode.BRAILLE: N_("braille"),
    ReadingMode.AUDIO: N_("audio"),
    ReadingMode.BOTH: N_("both"),
    Tracking.LOADING: N_("loading the page"),
    Tracking.READY: N_("ready"),
    Tracking.FOLLOWING: N_("following the line"),
    Tracking.PAUSED: N_("paused"),
    Tracking.LOST: N_("lost the line"),
    Tracking.END: N_("end of page"),
    Tracking.STOPPED: N_("stopped"),
    Tracking.FAILED: N_("page could not be read"),
    Tracking.DRIFT_ABOVE: N_("drifting above the line"),
    Tracking.DRIFT_BELOW: N_("drifting below the line"),
    Tracking.LINE_END: N_("end of the line"),
    Tracking.FOUND: N_("found the line again"),
    Tracking.CAMERA_DARK: N_("camera too dark"),
    Tracking.CAMERA_BRIGHT: N_("camera dazzled"),
    Tracking.CAMERA_BLURRED: N_("camera view blurred"),
    Tracking.NO_PAGE: N_("no page under the camera"),
    Tracking.NO_CAMERA: N_("no picture from the camera"),
}


def said(value: ReadingMode | Tracking) -> str:
    """A mode or tracking state in the app's language."""
    return _(_SAID.get(value, value.value))


_BAR = re.compile(r"\s*\[[#.]+\]")
_MA = re.compile(r"(\d) mA\b")


def speakable(text: str) -> str:
    """Screen text as it should be heard: no bar drawings, units in words."""
    return _MA.sub(r"\1 " + _("milliamps").replace("\\", "\\\\"), _BAR.sub("", text))


def milliamps(value: float) -> str:
    return _("{value} milliamps").format(value=f"{value:g}")


def intensity_phrase(state: ReadingState) -> str:
    return _("intensity {level}").format(level=milliamps(state.intensity_ma))


def speed_phrase(state: ReadingState) -> str:
    return _("speed {wpm} words per minute").format(wpm=state.speed_wpm)


def braille_phrase(state: ReadingState) -> str:
    return _("braille grade {grade} {code}").format(
        grade=state.braille_grade, code=state.braille_code.upper()
    )


def plural(n: int, one: str, many: str | None = None) -> str:
    """ "1 profile", "3 profiles"."""
    return f"{n} {one if n == 1 else (many or one + 's')}"


def profiles_count(n: int) -> str:
    """ "1 profile", "3 profiles", in the reader's language."""
    return (_("{count} profile") if n == 1 else _("{count} profiles")).format(count=n)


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
    names = []
    for part in parts:
        if part == "ctrl":
            names.append("Control")
        elif part in ("shift", "alt", "meta"):
            names.append(part.capitalize())
        elif len(part) == 1 or (part.startswith("f") and part[1:].isdigit()):
            names.append(part.upper())
        else:
            names.append(part.replace("_", " ").capitalize())
    return " ".join(names)


def status_phrase(state: ReadingState) -> str:
    """The state in one sentence (the plain mode's ``status`` and the Reading screen's summary)."""
    stim = "" if state.stimulation_on else _(", stimulation off")
    word = _(", word {word}").format(word=repr(state.word)) if state.word else ""
    calibrating = _("guided calibration running, ") if state.question == "calibration" else ""
    return (
        f"{calibrating}{said(state.tracking)}{stim}{word}, {page_position_phrase(state)}, "
        + _("mode {mode}").format(mode=said(state.mode))
        + ", "
        + _("{intensity} of at most {limit}").format(
            intensity=intensity_phrase(state), limit=milliamps(state.limit_ma)
        )
        + f", {speed_phrase(state)}"
        + f", {braille_phrase(state)}"
        + (
            ", " + _("{current} measured on the glove").format(current=milliamps(state.flowing_ma))
            if state.flowing_ma is not None and state.stimulation_on
            else ""
        )
    )


def page_position_phrase(state: ReadingState) -> str:
    """Where the reader is on the page (``ReadingState.position_label`` in the app's language)."""
    if not state.word_count:
        return _("no words yet")
    return _("word {index} of {count}, line {line}").format(
        index=state.word_index + 1, count=state.word_count, line=state.line + 1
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
        return _("mode {mode}").format(mode=said(st.mode))
    if kind is EventKind.PLAYING:
        return _("reading")
    if kind is EventKind.PAUSED:
        return _("paused")
    if kind is EventKind.END:
        return _("end of page")
    if kind is EventKind.STOPPED:
        return _("emergency stop, stimulation off. Press P to read again")
    if kind is EventKind.LIMIT:
        return _("limit: {detail}").format(detail=event.detail)
    if kind is EventKind.PROFILE:
        return (
            _("profile {name}: mode {mode}, {speed}, {intensity}").format(
                name=st.profile,
                mode=said(st.mode),
                speed=speed_phrase(st),
                intensity=intensity_phrase(st),
            )
            + f", {braille_phrase(st)}"
        )
    if kind is EventKind.LOADED:
        if not st.word_count:
            return _("the page has no words")
        return _("page ready, {count} words").format(count=st.word_count)
    if kind is EventKind.TRACKING:
        # Brief: the state alone ("drifting above the line"), or why the reading stopped.
        return said(st.tracking) + (f": {event.detail}" if event.detail else "")
    if kind is EventKind.ERROR:
        return _("error: {detail}").format(detail=event.detail)
    return None  # WORD and SPELL: the word itself is presented (braille or speech)
