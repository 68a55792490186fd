"""Keeps the helper's LCD in step with the presenter: word, mode, speed, intensity, faults."""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence

from app.presenter.events import ModeChanged, Paused, PresenterEvent, SpeedChanged, WordPresented
from drivers.lcd.status import StatusLcd


class LcdStatusListener:
    """A presenter listener that redraws the status LCD.

    Args:
        status: the LCD layout over an HD44780.
        mode: the reading mode at start.
        reading_speed_wpm: the speed at start.
        intensity_ma: reads the glove's present stimulation intensity (None if unknown).
        faults: reads the glove's active faults.
    """

    def __init__(
        self,
        status: StatusLcd,
        mode: str,
        reading_speed_wpm: int,
        intensity_ma: Callable[[], float | None] = lambda: None,
        faults: Callable[[], Sequence[str]] = tuple,
    ) -> None:
        self.status = status
        self.word = ""
        self.cells: tuple[int, ...] = ()
        self.mode = mode
        self.reading_speed_wpm = reading_speed_wpm
        self.paused = False
        self._intensity_ma = intensity_ma
        self._faults = faults
        self._lock = threading.Lock()  # the glove driver may call refresh() on a fault

    def __call__(self, event: PresenterEvent) -> None:
        if isinstance(event, WordPresented):
            self.word, self.mode, self.paused = event.text, event.mode, False
            self.cells = event.cells
        elif isinstance(event, ModeChanged):
            self.mode = event.mode
        elif isinstance(event, SpeedChanged):
            self.reading_speed_wpm = event.reading_speed_wpm
        elif isinstance(event, Paused):
            self.paused = event.paused
        else:
            return
        self.refresh()

    def refresh(self) -> list[str]:
        """Redraw now (e.g. when a fault appears between words)."""
        with self._lock:
            return self.status.update(
                self.word,
                self.mode,
                self._intensity_ma(),
                tuple(self._faults()),
                self.reading_speed_wpm,
                self.paused,
                self.cells,
            )
