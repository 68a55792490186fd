"""The commands the TUI and the plain mode share: one table of what each command does.

The TUI's keys and buttons (app/tui/app.py) and the plain mode's typed words (app/plain/app.py) both
dispatch through :data:`READING`, keyed by the key map's ids (app/tui/keymap.py), and both change
profiles through the functions below; only how the result is said differs (spoken and shown, or
printed). The voice's actions (app/voice/control.py) do the same through the backend.
"""

from __future__ import annotations

from collections.abc import Callable

from app.reading.backend import SPEED_STEP_WPM, ReadingBackend
from app.reading.profiles import ProfileSource, TuiProfile
from app.voice.seam import VoiceSeam

VOICE_OFF = "voice control is off in this run"


def toggle_play(backend: ReadingBackend) -> None:
    """P: start, pause or resume reading."""
    if backend.state().playing:
        backend.pause()
    else:
        backend.start()


def next_mode(backend: ReadingBackend, step: int = 1) -> None:
    """M: the next output mode (braille, audio, both), ``step`` places on."""
    mode = backend.state().mode
    for _ in range(step % 3):
        mode = mode.next()
    backend.set_mode(mode)


def change_speed(backend: ReadingBackend, delta_wpm: int) -> None:
    backend.set_speed(backend.state().speed_wpm + delta_wpm)


def set_level(backend: ReadingBackend, level: int) -> None:
    """Intensity level 1-10: that tenth of the limit."""
    backend.set_intensity(backend.state().limit_ma * level / 10)


def answer_comfort(backend: ReadingBackend, text: str, via: str = "key") -> bool:
    """A comfort rating for the question waiting (not every backend asks one)."""
    if backend.state().question != "comfort":
        return False
    answer = getattr(backend, "answer_comfort", None)
    return bool(callable(answer) and answer(text, via))


def digit(backend: ReadingBackend, level: int, via: str = "key") -> None:
    """A digit key: the answer to a comfort question while one waits (1-5), else a level."""
    if level <= 5 and answer_comfort(backend, str(level), via):
        return
    set_level(backend, level)


#: Every reading command, by its key-map id.
READING: dict[str, Callable[[ReadingBackend], None]] = {
    "stop": lambda b: b.emergency_stop(),
    "play": toggle_play,
    "repeat": lambda b: b.repeat(),
    "spell": lambda b: b.spell(),
    "next": lambda b: b.next(),
    "previous": lambda b: b.previous(),
    "line": lambda b: b.next_line(),
    "mode": next_mode,
    "faster": lambda b: change_speed(b, SPEED_STEP_WPM),
    "slower": lambda b: change_speed(b, -SPEED_STEP_WPM),
    "stronger": lambda b: b.stronger(),
    "weaker": lambda b: b.weaker(),
}

#: The Reading screen's buttons, by widget id -> command id.
BUTTONS: dict[str, str] = {
    "play": "play",
    "repeat": "repeat",
    "spell": "spell",
    "previous": "previous",
    "next": "next",
    "next_line": "line",
    "emergency": "stop",
}


def push_to_talk(voice: VoiceSeam | None) -> str | None:
    """F8 / ``talk``: listen for one command; returns what to tell the user when it cannot."""
    if voice is None:
        return VOICE_OFF
    return voice.push_to_talk()


def use_profile(profiles: ProfileSource, name: str, backend: ReadingBackend) -> TuiProfile:
    """Apply a profile and make it the device's starting one (raises ``BadInput`` if unknown)."""
    profile = profiles.get(name)
    select = getattr(profiles, "select", None)
    if callable(select):  # a store that remembers the device's profile starts with it
        select(profile.name)
    backend.apply(profile.reading_settings())  # its PROFILE event is announced
    return profile


def save_comfort(
    profiles: ProfileSource,
    name: str,
    backend: ReadingBackend,
    threshold_ma: float | None,
    comfort_max_ma: float | None,
) -> TuiProfile:
    """Save the intensity now and the marked values as the user's change; raises ``BadInput``
    when the profile refuses them (the caller applies the result)."""
    updated = profiles.get(name).replace(
        intensity_ma=backend.state().intensity_ma,
        threshold_ma=threshold_ma,
        comfort_max_ma=comfort_max_ma,
    )
    profiles.save(updated)
    return updated


def save_ceilings(
    profiles: ProfileSource,
    name: str,
    max_intensity_ma: float | None = None,
    max_session_minutes: int | None = None,
) -> TuiProfile:
    """The clinician's ceilings (only after the PIN); a lower maximum intensity lowers the
    stored intensity, threshold and comfort maximum with it. Raises ``BadInput`` out of range."""
    p = profiles.get(name)
    new_max = p.max_intensity_ma if max_intensity_ma is None else max_intensity_ma
    changes: dict[str, object] = {"max_intensity_ma": new_max}
    if max_session_minutes is not None:
        changes["max_session_minutes"] = max_session_minutes
    for field in ("intensity_ma", "threshold_ma", "comfort_max_ma"):
        value = getattr(p, field)
        if value is not None:
            changes[field] = min(value, new_max)
    updated = p.replace(**changes)
    profiles.save(updated, clinician=True)
    return updated


def ceilings_phrase(profile: TuiProfile) -> str:
    return (
        f"saved: maximum intensity {profile.max_intensity_ma:g} milliamps, "
        f"maximum session {profile.max_session_minutes} minutes"
    )
