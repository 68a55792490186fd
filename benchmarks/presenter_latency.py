"""Word handed to the presenter -> first cell at the braille output, and -> first speech audio.

Targets: first cell <= 10 ms median; first speech audio <= 150 ms median.
The word is handed over as the fingertip follower does (``word_entered``), to an idle presenter
running in its own thread; the cell time is when the output's ``show`` received it, the audio
time when the player started the clip (sounddevice: its first callback; null sink: play()).

usage: python -m benchmarks.presenter_latency
"""

from __future__ import annotations

import json
import statistics
import threading
import time
from collections.abc import Sequence

from app.braille import BrailleTranslator
from app.presenter import Presenter, PresenterSettings
from drivers.audio_out import AudioClip, open_player
from drivers.braille_out.base import BrailleOutput
from drivers.cells import Cell
from drivers.speech.base import EspeakSpeech, NullSpeech

WORDS = ("reading", "braille", "knowledge", "the", "finger", "page", "12", "Camera")
TRIALS = 40


class _TimedBraille(BrailleOutput):
    name = "timed"
    cells_at_once = 1

    def __init__(self) -> None:
        self.first = threading.Event()
        self.t_s = 0.0

    @classmethod
    def check(cls) -> bool:
        return True

    def show(self, cells: Sequence[Cell], text: str | None = None) -> None:
        if cells and not self.first.is_set():
            self.t_s = time.monotonic()
            self.first.set()


def _summary(latencies_s: list[float]) -> dict[str, float | int]:
    ms = sorted(x * 1000 for x in latencies_s)
    return {
        "median_ms": round(statistics.median(ms), 2),
        "p90_ms": round(ms[int(0.9 * (len(ms) - 1))], 2),
        "max_ms": round(ms[-1], 2),
        "n": len(ms),
    }


def first_cell(mode: str = "braille") -> dict[str, float | int]:
    braille = _TimedBraille()
    speech = NullSpeech()
    presenter = Presenter(
        braille, speech, BrailleTranslator(), PresenterSettings(mode=mode, reading_speed_wpm=60)
    )
    latencies = []
    with presenter:
        time.sleep(0.2)
        for i in range(TRIALS):
            braille.first.clear()
            t0 = time.monotonic()
            presenter.word_entered(WORDS[i % len(WORDS)], 1)
            if braille.first.wait(1.0):
                latencies.append(braille.t_s - t0)
            time.sleep(0.05)
    return _summary(latencies)


def first_audio() -> dict[str, object]:
    if not EspeakSpeech.check():
        return {"skipped": "espeak-ng is not installed"}
    player = open_player()
    speech = EspeakSpeech(player=player)
    started = threading.Event()
    real_play = player.play

    def play(clip: AudioClip) -> None:
        real_play(clip)
        started.set()

    player.play = play  # type: ignore[method-assign]
    presenter = Presenter(
        _TimedBraille(), speech, BrailleTranslator(), PresenterSettings(mode="audio")
    )
    latencies = []
    with presenter:
        time.sleep(0.2)
        for i in range(TRIALS):
            started.clear()
            t0 = time.monotonic()
            presenter.word_entered(WORDS[i % len(WORDS)], 1)
            if not started.wait(2.0):
                continue
            deadline = time.monotonic() + 0.5
            while player.first_audio_t_s is None and time.monotonic() < deadline:
                time.sleep(0.0005)
            if player.first_audio_t_s is not None:
                latencies.append(player.first_audio_t_s - t0)
            time.sleep(0.05)
    speech.close()
    return {"player": player.name, **_summary(latencies)}


def main() -> dict[str, object]:
    return {
        "word_to_first_cell_braille": first_cell("braille"),
        "word_to_first_cell_both": first_cell("both"),
        "word_to_first_speech_audio": first_audio(),
        "targets_ms": {"first_cell_median": 10, "first_speech_audio_median": 150},
    }


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
