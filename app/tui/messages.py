"""Messages the workers and the backend post to the TUI's event loop."""

from __future__ import annotations

from typing import TYPE_CHECKING

from textual.message import Message

from app.reading.backend import ReadingEvent

if TYPE_CHECKING:
    from app.reading.calibration import CalibrationOutcome


class StateChanged(Message):
    """The reading backend changed; posted from whatever thread made the change."""

    def __init__(self, event: ReadingEvent) -> None:
        super().__init__()
        self.event = event


class SettingChanged(Message):
    """A setting control asks for a new value (the app passes it to the backend)."""

    def __init__(self, setting_id: str, step: int) -> None:
        super().__init__()
        self.setting_id = setting_id
        self.step = step


class Notice(Message):
    """News from a helper thread (voice control unavailable), said in its turn."""

    def __init__(self, text: str) -> None:
        super().__init__()
        self.text = text


class CalibrationPrompt(Message):
    """The guided calibration asks a question (posted from its worker)."""

    def __init__(self, text: str, level_ma: float, trial: int) -> None:
        super().__init__()
        self.text = text
        self.level_ma = level_ma
        self.trial = trial  # the number of the trial this question is about, from 1


class CalibrationFinished(Message):
    """The guided calibration's run is over (a result to store, or why there is none)."""

    def __init__(self, outcome: CalibrationOutcome) -> None:
        super().__init__()
        self.outcome = outcome
