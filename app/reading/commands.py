"""The commands the TUI and the plain mode share: one table of what each command does.

The TUI's keys and buttons (app/tui/app.py) and the plain mode's typed words (app/plain/app.py) both
dispatch through :data:`READING`, keyed by the key map's ids (app/tui/keymap.py), and both change
profiles through the functions below; only how the result is said differs (spoken and shown, or
printed). The voice's actions (app/voice/control.py) do the same through the backend.
"""

from __future__ import annotations

from collections.abc import Callable

from app.errors import BadInput
from app.reading.backend import SPEED_STEP_WPM, ReadingBackend
from app.reading.phrases import plural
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


def toggle_grade(backend: ReadingBackend) -> None:
    """G: braille grade 1 <-> 2 (the page is re-translated and the change said)."""
    st = backend.state()
    backend.set_braille(1 if st.braille_grade == 2 else 2, st.braille_code)


def toggle_code(backend: ReadingBackend) -> None:
    """C: braille code UEB <-> EBAE."""
    st = backend.state()
    backend.set_braille(st.braille_grade, "ebae" if st.braille_code == "ueb" else "ueb")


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
    "grade": toggle_grade,
    "code": toggle_code,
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


# -- profiles: create, duplicate, rename, delete (the Profiles screen and the plain mode) ---------

CEILING_FIELDS = ("max_intensity_ma", "max_session_minutes")


def profiles_phrase(profiles: ProfileSource) -> str:
    return f"{plural(len(profiles.names()), 'profile')} on this device"


def _ceilings(p: TuiProfile) -> tuple[float, int]:
    return p.max_intensity_ma, p.max_session_minutes


def _default_ceilings(profiles: ProfileSource) -> tuple[float, int]:
    get = getattr(profiles, "default_ceilings", None)
    return get() if callable(get) else _ceilings(TuiProfile("new"))


def _check_name(profiles: ProfileSource, name: str) -> str:
    name = name.strip()
    if not name:
        raise BadInput("a profile needs a name: type it first")
    if name.lower() in (n.lower() for n in profiles.names()):
        raise BadInput(f"a profile named {name} already exists")
    return name


def _store(profiles: ProfileSource, profile: TuiProfile, clinician: bool) -> None:
    create = getattr(profiles, "create", None)
    if not callable(create):
        raise BadInput("profiles cannot be created on this device")
    create(profile, clinician=clinician)


NEEDS_PIN = "the clinician's ceilings go with it, so this needs the clinician PIN: F5 first"


def create_profile(
    profiles: ProfileSource, name: str, in_use: TuiProfile, clinician: bool = False
) -> TuiProfile:
    """A new profile with the model's safe defaults. Without the clinician it may not start
    above the ceilings of the profile in use (a new profile must not be a way past them)."""
    name = _check_name(profiles, name)
    max_ma, minutes = _default_ceilings(profiles)
    new = TuiProfile(name).replace(max_intensity_ma=max_ma, max_session_minutes=minutes)
    if not clinician and (max_ma > in_use.max_intensity_ma or minutes > in_use.max_session_minutes):
        raise BadInput(
            f"a new profile starts at the default ceiling of {max_ma:g} milliamps and "
            f"{minutes} minutes, above {in_use.name}'s; creating it needs the clinician PIN: "
            "F5 first"
        )
    new = new.replace(intensity_ma=min(new.intensity_ma, max_ma))
    _store(profiles, new, clinician)
    return new


def duplicate_profile(
    profiles: ProfileSource, name: str, source: TuiProfile, clinician: bool = False
) -> TuiProfile:
    """A copy of ``source`` under a new name, its ceilings too (those need the clinician unless
    they are the defaults)."""
    name = _check_name(profiles, name)
    if not clinician and _ceilings(source) != _default_ceilings(profiles):
        raise BadInput(f"duplicate {source.name}: {NEEDS_PIN}")
    new = source.replace(name=name)
    _store(profiles, new, clinician)
    return new


def rename_profile(
    profiles: ProfileSource, old: TuiProfile, name: str, clinician: bool = False
) -> TuiProfile:
    """The same settings under a new name (stored anew, then the old name deleted)."""
    name = _check_name(profiles, name)
    if not clinician and _ceilings(old) != _default_ceilings(profiles):
        raise BadInput(f"rename {old.name}: {NEEDS_PIN}")
    new = old.replace(name=name)
    _store(profiles, new, clinician)
    delete = getattr(profiles, "delete", None)
    if callable(delete):
        delete(old.name, clinician=clinician)
    return new


def delete_profile_check(profiles: ProfileSource, name: str, in_use: str) -> str:
    """The stored name of a profile that may be deleted; raises ``BadInput`` saying why not."""
    if not name.strip():
        raise BadInput("type the name of the profile to delete first")
    known = {n.lower(): n for n in profiles.names()}
    stored = known.get(name.strip().lower())
    if stored is None:
        raise BadInput(f"no profile named {name.strip()!r}")
    if stored == in_use:
        raise BadInput(f"{stored} is in use: use another profile first, then delete it")
    if len(known) == 1:
        raise BadInput("the last profile cannot be deleted")
    return stored


def delete_profile(profiles: ProfileSource, name: str, in_use: str, clinician: bool = False) -> str:
    """Delete a profile that is not in use (and never the last one)."""
    stored = delete_profile_check(profiles, name, in_use)
    delete = getattr(profiles, "delete", None)
    if not callable(delete):
        raise BadInput("profiles cannot be deleted on this device")
    delete(stored, clinician=clinician)
    return stored
