"""The fingertip follower's events presented for real: words to the presenter (braille on the
simulated or real glove, speech, or both), cues to its earcons and tracking-lost handling."""

from __future__ import annotations

import logging

from app.braille import BrailleTranslator
from app.presenter import Presenter, PresenterSettings
from drivers.braille_out.base import BrailleOutput
from drivers.speech.base import SpeechOutput

log = logging.getLogger(__name__)

CUE_EARCONS = {
    "line_end": "line_end",
    "drift_above": "drift_above",
    "drift_below": "drift_below",
    "recovered": "tracking_recovered",
}


class LivePresenter:
    """What ``present_events`` drives: a running Presenter fed word by word."""

    def __init__(
        self, braille: BrailleOutput, speech: SpeechOutput, settings: PresenterSettings
    ) -> None:
        self.braille = braille
        self.speech = speech
        self.presenter = Presenter(
            braille,
            speech,
            BrailleTranslator(settings.grade, settings.code, settings.language),
            settings,
        )
        self.presenter.start()

    def present_word(self, text: str, line: int) -> None:
        self.presenter.word_entered(text, line)

    def present_cue(self, kind: str, line: int | None) -> None:
        if kind == "lost":
            self.presenter.tracking_lost()
        elif kind in CUE_EARCONS:
            # The presenter plays the next-line tone itself when words change line; these
            # guide the finger between words (FingerReader- and HandSight-style cues).
            self.speech.play_earcon(CUE_EARCONS[kind])
        else:
            log.debug("cue %s on line %s not presented", kind, line)

    def close(self) -> None:
        try:
            self.presenter.close()
        finally:
            self.braille.close()
            self.speech.close()
