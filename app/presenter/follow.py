"""The fingertip follower's events presented for real, for ``fingereye follow --mode``: words to
the presenter (braille on the simulated or real glove, speech, or both), cues to the presenter's
cue mapping (earcons, the glove blanked). The app's reading screens use the same presenter
through :class:`app.reading.follow_backend.FollowReadingBackend`."""

from __future__ import annotations

import logging
from collections.abc import Sequence

from app.braille import BrailleTranslator
from app.presenter import Presenter, PresenterSettings
from drivers.braille_out.base import BrailleOutput
from drivers.cells import Cell
from drivers.speech.base import SpeechOutput

log = logging.getLogger(__name__)


class LivePresenter:
    """What ``present_events`` drives: a running Presenter fed word by word."""

    def __init__(
        self,
        braille: BrailleOutput,
        speech: SpeechOutput,
        settings: PresenterSettings,
        owns_outputs: bool = True,
    ) -> None:
        self.braille = braille
        self.owns_outputs = owns_outputs
        self.speech = speech
        self.presenter = Presenter(
            braille,
            speech,
            BrailleTranslator(settings.grade, settings.code, settings.language),
            settings,
        )
        self.presenter.start()

    def present_word(self, text: str, line: int, cells: Sequence[Cell] | None = None) -> None:
        """A followed word, with its cells in context when the page's braille is known."""
        self.presenter.word_entered(text, line, cells)

    def present_cue(self, kind: str, line: int | None) -> None:
        self.presenter.cue(kind)  # the presenter maps cues to earcons and the glove, by mode

    def close(self) -> None:
        try:
            self.presenter.close()
        finally:
            if self.owns_outputs:
                self.braille.close()
                self.speech.close()
