"""What the presenter tells its listeners (session log, TUI): small dataclasses."""

from __future__ import annotations

from dataclasses import dataclass

from drivers.cells import Cell

MODES = ("braille", "audio", "both")


@dataclass(frozen=True)
class WordPresented:
    index: int  # position of the word on the page (or in the stream)
    text: str
    line: int
    mode: str
    cells: tuple[Cell, ...]
    t_s: float  # monotonic time its first cell or its speech started
    repeated: bool = False  # asked for again (repeat, previous word, after a pause)


@dataclass(frozen=True)
class WordSpelled:
    index: int
    text: str
    t_s: float


@dataclass(frozen=True)
class ModeChanged:
    mode: str
    previous: str
    t_s: float


@dataclass(frozen=True)
class SpeedChanged:
    reading_speed_wpm: int
    t_s: float


@dataclass(frozen=True)
class Paused:
    paused: bool  # True on pause, False on resume
    index: int  # the word reading resumes at
    t_s: float


@dataclass(frozen=True)
class LineEnded:
    line: int
    t_s: float


@dataclass(frozen=True)
class PageEnded:
    words: int
    t_s: float


@dataclass(frozen=True)
class TrackingLost:
    t_s: float


PresenterEvent = (
    WordPresented
    | WordSpelled
    | ModeChanged
    | SpeedChanged
    | Paused
    | LineEnded
    | PageEnded
    | TrackingLost
)
