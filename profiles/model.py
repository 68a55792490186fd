"""A user's profile: reading, speech and stimulation settings, and the clinician's ceilings.

Every setting is declared once, as data (:data:`SETTINGS`): its kind, range, unit, a spoken label,
and whether only a clinician may change it. :class:`Profile` validates itself on creation, so a
profile that exists is always within range and under its ceilings.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

from drivers.files import shorten
from profiles import languages
from profiles.errors import CeilingExceeded, InvalidSetting

OutputMode = Literal["braille", "audio", "both"]
BrailleCode = Literal["ueb", "ebae"]

OUTPUT_MODES: tuple[str, ...] = ("braille", "audio", "both")
BRAILLE_CODES: tuple[str, ...] = ("ueb", "ebae")
ELECTRODE_COUNTS: tuple[int, ...] = (6, 8)
# vision.ocr's engines a reader may choose (auto: both, each where it reads best)
OCR_ENGINES: tuple[str, ...] = ("auto", "tesseract", "rapidocr")
# The glove's op-amp cannot drive more than 10 mA; no setting may ask for more.
HARDWARE_MAX_MA = 10.0
NAME_PATTERN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9 ._-]{0,39}$")
VOICE_PATTERN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9+/._-]{0,39}$")


@dataclass(frozen=True)
class Setting:
    """How one profile field is validated, named aloud and who may change it."""

    name: str
    kind: type
    label: str  # what the app says: "intensity"
    unit: str = ""  # spoken unit: "milliamps"
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[Any, ...] = ()
    clinician_only: bool = False
    help: str = ""


SETTINGS: dict[str, Setting] = {
    s.name: s
    for s in (
        Setting("language", str, "language",
                help="the reader's language (en, de, fr, es, pt, nl, pl, cs, da, no, ru, hi),"
                " or several for OCR like de+en, or auto to detect the page's"),
        Setting("output_mode", str, "output mode", choices=OUTPUT_MODES,
                help="braille through the glove, audio (speech), or both"),
        Setting("braille_grade", int, "braille grade", choices=(1, 2),
                help="1 uncontracted, 2 contracted"),
        Setting("braille_code", str, "braille code", choices=BRAILLE_CODES,
                help="ueb (Unified English Braille) or ebae (English Braille American Edition)"),
        Setting("reading_speed_wpm", int, "reading speed", "words per minute", 10, 400,
                help="pace of words presented"),
        Setting("speech_voice", str, "voice", help="espeak-ng voice, e.g. en-us"),
        Setting("ocr_engine", str, "reading engine", choices=OCR_ENGINES,
                help="auto (both, each where it reads best), tesseract or rapidocr"),
        Setting("speech_rate_wpm", int, "speech rate", "words per minute", 80, 450),
        Setting("speech_volume", float, "speech volume", "", 0.0, 1.0, help="0 silent to 1 full"),
        Setting("intensity_ma", float, "intensity", "milliamps", 0.0, HARDWARE_MAX_MA,
                help="stimulation current; never above comfort maximum or the clinician ceiling"),
        Setting("phase_width_us", int, "phase width", "microseconds", 20, 1000),
        Setting("pulse_rate_hz", float, "pulse rate", "hertz", 1.0, 1000.0),
        Setting("electrode_gains", tuple, "electrode gains", "", 0.0, 1.0,
                help="one gain per electrode (6 or 8), each 0 to 1, scaling the intensity"),
        Setting("perception_threshold_ma", float, "perception threshold", "milliamps",
                0.0, HARDWARE_MAX_MA, help="the weakest current the user feels"),
        Setting("comfort_max_ma", float, "comfort maximum", "milliamps", 0.0, HARDWARE_MAX_MA,
                help="the strongest current that stays comfortable"),
        Setting("max_intensity_ma", float, "maximum intensity", "milliamps", 0.0,
                HARDWARE_MAX_MA, clinician_only=True, help="clinician ceiling"),
        Setting("max_session_minutes", int, "maximum session", "minutes", 1, 240,
                clinician_only=True, help="clinician ceiling on one session's length"),
    )
}  # fmt: skip

CEILINGS: tuple[str, ...] = tuple(n for n, s in SETTINGS.items() if s.clinician_only)


@dataclass(frozen=True)
class Profile:
    """One user's settings; always valid (checked in ``__post_init__``)."""

    name: str
    language: str = languages.DEFAULT
    output_mode: str = "braille"
    braille_grade: int = 2
    braille_code: str = "ueb"
    reading_speed_wpm: int = 60
    speech_voice: str = "en-us"
    ocr_engine: str = "auto"
    speech_rate_wpm: int = 175
    speech_volume: float = 1.0
    intensity_ma: float = 1.5
    phase_width_us: int = 200
    pulse_rate_hz: float = 50.0
    electrode_gains: tuple[float, ...] = field(default=(1.0,) * 6)
    perception_threshold_ma: float = 1.0
    comfort_max_ma: float = 3.0
    max_intensity_ma: float = 4.0
    max_session_minutes: int = 30

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not NAME_PATTERN.match(self.name):
            raise InvalidSetting(
                f"profile name {_r(self.name)} must be 1-40 letters, digits, spaces, '.', '_' or"
                " '-', starting with a letter or digit"
            )
        for name, setting in SETTINGS.items():
            object.__setattr__(self, name, _coerce(setting, getattr(self, name)))
        object.__setattr__(self, "language", languages.normalise(self.language))
        if not VOICE_PATTERN.match(self.speech_voice):
            raise InvalidSetting(
                f"speech_voice {_r(self.speech_voice)} is not a voice name (like en-us or en+m3)"
            )
        self._check_relations()

    def _check_relations(self) -> None:
        if self.perception_threshold_ma > self.comfort_max_ma:
            raise InvalidSetting(
                f"perception threshold {self.perception_threshold_ma:g} mA is above the comfort"
                f" maximum {self.comfort_max_ma:g} mA"
            )
        if self.intensity_ma > self.max_intensity_ma:
            raise CeilingExceeded(
                f"intensity {self.intensity_ma:g} mA is above the clinician's maximum intensity"
                f" {self.max_intensity_ma:g} mA"
            )
        if self.comfort_max_ma > self.max_intensity_ma:
            raise CeilingExceeded(
                f"comfort maximum {self.comfort_max_ma:g} mA is above the clinician's maximum"
                f" intensity {self.max_intensity_ma:g} mA"
            )
        if self.intensity_ma > self.comfort_max_ma:
            raise InvalidSetting(
                f"intensity {self.intensity_ma:g} mA is above the comfort maximum"
                f" {self.comfort_max_ma:g} mA"
            )
        if self.peak_electrode_ma > self.max_intensity_ma + 1e-9:
            raise CeilingExceeded(
                f"intensity {self.intensity_ma:g} mA times the largest electrode gain"
                f" {max(self.electrode_gains):g} is above the maximum intensity"
                f" {self.max_intensity_ma:g} mA"
            )

    @property
    def peak_electrode_ma(self) -> float:
        """The largest current any one electrode would be asked for."""
        return self.intensity_ma * max(self.electrode_gains)

    def replace(self, **changes: Any) -> Profile:
        """A copy with some settings changed, validated like a new profile."""
        unknown = sorted(set(changes) - set(SETTINGS) - {"name"})
        if unknown:
            raise InvalidSetting(f"unknown setting {_r(unknown[0])}; known: {', '.join(SETTINGS)}")
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["electrode_gains"] = list(self.electrode_gains)
        return d

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Profile:
        """A profile from a mapping (TOML, JSON, database row); unknown keys are refused."""
        unknown = sorted(set(data) - set(SETTINGS) - {"name"})
        if unknown:
            raise InvalidSetting(f"unknown setting {_r(unknown[0])}; known: {', '.join(SETTINGS)}")
        if "name" not in data:
            raise InvalidSetting("a profile needs a name")
        return cls(**dict(data))


def describe(name: str, value: Any) -> str:
    """A setting and its value as the app would say it: "intensity 4.5 milliamps"."""
    setting = SETTINGS.get(name)
    if setting is None:
        return f"{name} {value}"
    if isinstance(value, tuple | list):
        text = ", ".join(f"{v:g}" for v in value)
    elif isinstance(value, float):
        text = f"{value:g}"
    else:
        text = str(value)
    return " ".join(p for p in (setting.label, text, setting.unit) if p)


def parse_value(name: str, text: str) -> Any:
    """A setting's value from the text a user typed (``set NAME VALUE`` on the command line)."""
    setting = SETTINGS.get(name)
    if setting is None:
        raise InvalidSetting(f"unknown setting {_r(name)}; known: {', '.join(SETTINGS)}")
    if setting.kind is tuple:
        parts = [p for p in re.split(r"[,\s]+", text.strip()) if p]
        return tuple(_number(name, p, float) for p in parts)
    if setting.kind in (int, float):
        return _number(name, text, setting.kind)
    return text.strip()


def _number(name: str, text: str, kind: type) -> float | int:
    try:
        value = float(text)
    except ValueError:
        raise InvalidSetting(f"{name} must be a number, not {_r(text)}") from None
    if kind is int:
        if not value.is_integer():
            raise InvalidSetting(f"{name} must be a whole number, not {_r(text)}")
        return int(value)
    return value


def _coerce(setting: Setting, value: Any) -> Any:
    name = setting.name
    if setting.kind is tuple:
        return _coerce_gains(setting, value)
    if setting.kind is str:
        if not isinstance(value, str) or not value.strip():
            raise InvalidSetting(f"{name} must be text")
        value = value.strip().lower() if setting.choices else value.strip()
    elif setting.kind is int:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InvalidSetting(f"{name} must be a whole number, not {_r(value)}")
        if isinstance(value, float) and not (math.isfinite(value) and value.is_integer()):
            raise InvalidSetting(f"{name} must be a whole number, not {_r(value)}")
        if abs(value) > 10**15:  # far outside every range; float() of it would overflow
            raise InvalidSetting(f"{name} {_r(value)} is outside its range")
        value = int(value)
    else:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InvalidSetting(f"{name} must be a number, not {_r(value)}")
        try:
            value = float(value)
        except OverflowError:  # a 400-digit integer
            raise InvalidSetting(f"{name} {_r(value)} is outside its range") from None
        if not math.isfinite(value):
            raise InvalidSetting(f"{name} must be a finite number")
    if setting.choices and value not in setting.choices:
        options = ", ".join(str(c) for c in setting.choices)
        raise InvalidSetting(f"{name} must be one of {options}, not {_r(value)}")
    _check_range(setting, value)
    return value


def _coerce_gains(setting: Setting, value: Any) -> tuple[float, ...]:
    if isinstance(value, str) or not isinstance(value, tuple | list):
        raise InvalidSetting("electrode_gains must be a list of numbers")
    if len(value) not in ELECTRODE_COUNTS:
        raise InvalidSetting(
            f"electrode_gains needs 6 or 8 values (one per electrode), not {len(value)}"
        )
    gains = []
    for i, g in enumerate(value, start=1):
        if isinstance(g, bool) or not isinstance(g, int | float) or not math.isfinite(g):
            raise InvalidSetting(f"electrode {i} gain must be a number, not {_r(g)}")
        if not 0.0 <= g <= 1.0:
            raise InvalidSetting(f"electrode {i} gain {g:g} is outside 0-1")
        gains.append(float(g))
    return tuple(gains)


def _r(value: Any) -> str:
    """A value as a message quotes it: repr, one line, long ones cut (a 10 MB name is not)."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10**15:
        return f"a {len(str(abs(value)))}-digit number"
    return shorten(repr(value))


def _check_range(setting: Setting, value: float) -> None:
    lo, hi = setting.minimum, setting.maximum
    if lo is None or hi is None:
        return
    if not lo <= value <= hi:
        unit = f" {setting.unit}" if setting.unit else ""
        raise InvalidSetting(f"{setting.name} {value:g}{unit} is outside {lo:g}-{hi:g}{unit}")
