"""Messages the workers and the backend post to the TUI's event loop."""

from __future__ import annotations

from textual.message import Message

from app.tui.backend import ReadingEvent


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
