"""The recogniser in its own process answers as the in-process one, question state included."""

from __future__ import annotations

from app.voice.commands import Answer, Navigate
from app.voice.process import ProcessRecognizer
from tests.conftest import DATA
from tests.unit.voice.conftest import read_wav

LEFT = DATA / "speech" / "commands" / "left" / "audio_05-09-12-47-14-469bjhey9vx.wav"


def test_the_child_decodes_with_and_without_a_question(espeak) -> None:  # type: ignore[no-untyped-def]
    recognizer = ProcessRecognizer()
    try:
        yes = espeak("yes")
        assert recognizer.decode(yes, answers=True).action == Answer(True)
        assert not isinstance(recognizer.decode(yes).action, Answer)
        # the real "left" that was heard as "yes" while answers were always in the grammar
        assert recognizer.decode(read_wav(LEFT)).action == Navigate("left")
    finally:
        recognizer.close()
