"""What the session log accepts (records) and what it reports back (log events).

These are the log's own input types, kept small and explicit so the glove driver's and the
presenter's events can be adapted to them in one place (see docs/clinician.md for the mapping).
Times are Unix seconds (``time.time()``) so records of different processes line up.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Literal

Mode = Literal["braille", "audio", "both"]
AnswerVia = Literal["key", "voice"]
AdverseKind = Literal["pain", "tingling", "redness", "other"]
ADVERSE_KINDS: tuple[str, ...] = ("pain", "tingling", "redness", "other")
MODES: tuple[str, ...] = ("braille", "audio", "both")


def now_unix_s() -> float:
    return time.time()


@dataclass(frozen=True)
class SessionStart:
    """A reading session begins: who, on which device, with which settings."""

    user: str
    device_id: str
    profile: dict[str, Any]
    mode: str = "braille"
    t_unix_s: float = field(default_factory=now_unix_s)

    def __post_init__(self) -> None:
        if not self.user.strip():
            raise ValueError("a session needs a user name")
        if self.mode not in MODES:
            raise ValueError(f"mode {self.mode!r} is not one of {', '.join(MODES)}")


@dataclass(frozen=True)
class ElectrodeSummary:
    """One electrode's stimulation over one second (the glove driver's telemetry)."""

    electrode: int
    mean_current_ma: float
    max_current_ma: float
    voltage_v: float
    impedance_kohm: float
    t_unix_s: float = field(default_factory=now_unix_s)


@dataclass(frozen=True)
class WordPresented:
    """A word reached the user (braille, speech or both)."""

    word: str
    cells: tuple[int, ...] = ()
    t_unix_s: float = field(default_factory=now_unix_s)


@dataclass(frozen=True)
class Pause:
    """Reading paused (``paused=True``) or resumed (``paused=False``)."""

    paused: bool
    reason: str = ""
    t_unix_s: float = field(default_factory=now_unix_s)


@dataclass(frozen=True)
class ModeChanged:
    mode: str
    t_unix_s: float = field(default_factory=now_unix_s)


@dataclass(frozen=True)
class IntensityChanged:
    intensity_ma: float
    electrode: int | None = None
    t_unix_s: float = field(default_factory=now_unix_s)


@dataclass(frozen=True)
class Fault:
    """A stimulation or device fault (over-current, open electrode, HV out of range...)."""

    code: str
    message: str = ""
    electrode: int | None = None
    t_unix_s: float = field(default_factory=now_unix_s)


@dataclass(frozen=True)
class EmergencyStop:
    source: str = ""  # "key", "voice", "driver", "limit"...
    t_unix_s: float = field(default_factory=now_unix_s)


@dataclass(frozen=True)
class ComfortRating:
    """The user's comfort, 1 (very uncomfortable) to 5 (very comfortable)."""

    rating: int
    via: str = "key"
    t_unix_s: float = field(default_factory=now_unix_s)

    def __post_init__(self) -> None:
        if not isinstance(self.rating, int) or not 1 <= self.rating <= 5:
            raise ValueError(f"comfort rating {self.rating!r} is not 1-5")


@dataclass(frozen=True)
class AdverseEvent:
    kind: str
    note: str = ""
    t_unix_s: float = field(default_factory=now_unix_s)

    def __post_init__(self) -> None:
        if self.kind not in ADVERSE_KINDS:
            raise ValueError(
                f"adverse event {self.kind!r} is not one of {', '.join(ADVERSE_KINDS)}"
            )


@dataclass(frozen=True)
class LimitNotice:
    """A prolonged-use warning ahead of a limit, or the limit itself (``reached=True``)."""

    limit: str  # "session" or "daily"
    remaining_s: float
    reached: bool = False
    t_unix_s: float = field(default_factory=now_unix_s)


@dataclass(frozen=True)
class SessionEnd:
    reason: str = "ended"
    t_unix_s: float = field(default_factory=now_unix_s)


Record = (
    ElectrodeSummary
    | WordPresented
    | Pause
    | ModeChanged
    | IntensityChanged
    | Fault
    | EmergencyStop
    | ComfortRating
    | AdverseEvent
    | LimitNotice
    | SessionEnd
)

# Written at once rather than with the next batch: what a clinician must never miss.
URGENT_RECORDS = (Fault, EmergencyStop, AdverseEvent, LimitNotice, SessionEnd)


# --- what the log reports to the program (from its writer thread) ---------------------------


@dataclass(frozen=True)
class LogEvent:
    t_unix_s: float
    message: str


@dataclass(frozen=True)
class LogDiskFull(LogEvent):
    """Records cannot be saved: the disk (or the database's size limit) is full."""

    pending_records: int


@dataclass(frozen=True)
class LogWriteFailed(LogEvent):
    """Records cannot be saved for another reason (I/O error, database locked too long)."""

    pending_records: int


@dataclass(frozen=True)
class LogRecovered(LogEvent):
    """Saving works again; the records held in memory meanwhile are now saved."""

    written_records: int


@dataclass(frozen=True)
class LogRecordsDropped(LogEvent):
    """Records were lost because the log fell too far behind (queue or memory bound)."""

    count: int
