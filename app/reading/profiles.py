"""The profile seam: what the TUI needs from the profile store, and an in-memory default.

The real store (``profiles/``, SQLite) plugs in by satisfying :class:`ProfileSource`; the TUI only
lists names, reads one profile, and saves the comfort and ceiling values it changed.
"""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from app.errors import BadInput
from app.reading.backend import HARDWARE_MAX_MA, ReadingMode, ReadingSettings


class ProfileRangeError(BadInput):
    """A value outside what a profile may hold."""


@dataclass(frozen=True)
class TuiProfile:
    """The settings the TUI shows and changes."""

    name: str
    output_mode: ReadingMode = ReadingMode.BRAILLE
    braille_grade: int = 2
    braille_code: str = "ueb"
    reading_speed_wpm: int = 60
    speech_rate_wpm: int = 175
    intensity_ma: float = 2.0
    threshold_ma: float | None = None  # the user's measured perception threshold
    comfort_max_ma: float | None = None  # the user's measured comfort maximum
    max_intensity_ma: float = 6.0  # clinician ceiling; the user cannot raise it
    max_session_minutes: int = 30  # clinician ceiling
    # For the glove and speech; None keeps what they have (the in-memory profiles set none).
    phase_width_us: int | None = None
    pulse_rate_hz: float | None = None
    speech_volume: float | None = None
    speech_voice: str | None = None
    electrode_gains: tuple[float, ...] | None = None  # the profile's, one per electrode
    language: str = "en"  # the reader's language (profiles/languages.py): de, de+en

    def __post_init__(self) -> None:
        if not self.name.strip():
            raise ProfileRangeError("a profile needs a name")
        if not 0 < self.max_intensity_ma <= HARDWARE_MAX_MA:
            raise ProfileRangeError(
                f"maximum intensity {self.max_intensity_ma:g} mA is outside 0-{HARDWARE_MAX_MA:g}"
            )
        if not 1 <= self.max_session_minutes <= 240:
            raise ProfileRangeError(
                f"maximum session {self.max_session_minutes} minutes is outside 1-240"
            )
        for label, value in (
            ("intensity", self.intensity_ma),
            ("perception threshold", self.threshold_ma),
            ("comfort maximum", self.comfort_max_ma),
        ):
            if value is not None and not 0 <= value <= self.max_intensity_ma:
                raise ProfileRangeError(
                    f"{label} {value:g} mA is outside 0-{self.max_intensity_ma:g} (the ceiling)"
                )
        if not 10 <= self.reading_speed_wpm <= 400:
            raise ProfileRangeError(f"reading speed {self.reading_speed_wpm} wpm is outside 10-400")

    @property
    def limit_ma(self) -> float:
        """The highest intensity this user gets: the comfort maximum, never above the ceiling."""
        if self.comfort_max_ma:
            return min(self.comfort_max_ma, self.max_intensity_ma)
        return self.max_intensity_ma

    def reading_settings(self) -> ReadingSettings:
        return ReadingSettings(
            self.output_mode,
            self.reading_speed_wpm,
            self.intensity_ma,
            self.limit_ma,
            self.name,
            ceiling_ma=self.max_intensity_ma,
            max_session_minutes=self.max_session_minutes,
            phase_width_us=self.phase_width_us,
            pulse_rate_hz=self.pulse_rate_hz,
            speech_rate_wpm=self.speech_rate_wpm,
            speech_volume=self.speech_volume,
            speech_voice=self.speech_voice,
            electrode_gains=self.electrode_gains,
            braille_grade=self.braille_grade,
            braille_code=self.braille_code,
        )

    def summary(self) -> str:
        return (
            f"{self.output_mode.value}, {self.reading_speed_wpm} words per minute, "
            f"grade {self.braille_grade} {self.braille_code.upper()}"
        )

    def replace(self, **changes: object) -> TuiProfile:
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]


@runtime_checkable
class ProfileSource(Protocol):
    """Where profiles come from; the TUI calls these on its own thread (they must be quick)."""

    def names(self) -> list[str]: ...

    def get(self, name: str) -> TuiProfile:
        """The named profile; raises :class:`app.errors.BadInput` if there is none."""
        ...

    def save(self, profile: TuiProfile, clinician: bool = False) -> None:
        """Store a changed profile atomically; ceilings change only with ``clinician`` (the
        Clinician screen, after the PIN). Raises :class:`app.errors.BadInput` when refused."""
        ...

    def default_name(self) -> str: ...


class InMemoryProfiles:
    """Profiles held in memory: the demo's and the tests' source."""

    def __init__(self, profiles: Iterable[TuiProfile] | None = None) -> None:
        items = list(profiles) if profiles is not None else [TuiProfile("default")]
        if not items:
            raise ProfileRangeError("at least one profile is needed")
        self._lock = threading.Lock()
        self._profiles = {p.name: p for p in items}
        self._default = items[0].name

    def names(self) -> list[str]:
        with self._lock:
            return list(self._profiles)

    def get(self, name: str) -> TuiProfile:
        with self._lock:
            try:
                return self._profiles[name]
            except KeyError:
                known = ", ".join(self._profiles)
                raise BadInput(f"no profile named {name!r} (known: {known})") from None

    def save(self, profile: TuiProfile, clinician: bool = False) -> None:
        with self._lock:
            self._profiles[profile.name] = profile

    def default_name(self) -> str:
        return self._default

    def create(self, profile: TuiProfile, clinician: bool = False) -> None:
        with self._lock:
            if profile.name.lower() in (n.lower() for n in self._profiles):
                raise BadInput(f"a profile named {profile.name!r} already exists")
            self._profiles[profile.name] = profile

    def delete(self, name: str, clinician: bool = False) -> None:
        with self._lock:
            if name not in self._profiles:
                raise BadInput(f"no profile named {name!r}")
            del self._profiles[name]
            if self._default == name:
                self._default = next(iter(self._profiles), "")

    def default_ceilings(self) -> tuple[float, int]:
        d = TuiProfile("new")
        return d.max_intensity_ma, d.max_session_minutes
