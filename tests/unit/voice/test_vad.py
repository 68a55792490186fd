"""The three voice activity detectors on real audio: a word is speech, a quiet room is not."""

from __future__ import annotations

import numpy as np
import pytest

from app.voice.endpoint import Endpointer, SpeechEnded
from app.voice.vad import DETECTORS, PREFERENCE, open_detector
from tests.conftest import DATA
from tests.unit.voice.conftest import read_wav

WORD = read_wav(DATA / "speech" / "commands" / "five" / "audio_05-08-23-27-46-575qw_raep5.wav")
QUIET = np.random.default_rng(0).normal(0, 30, 16000).astype(np.int16)


def _speech_share(name: str, samples: np.ndarray) -> float:
    detector = open_detector(name)
    frames = [samples[i : i + 160] for i in range(0, len(samples) // 160 * 160, 160)]
    return float(np.mean([detector.is_speech(f) for f in frames]))


@pytest.mark.parametrize("name", sorted(DETECTORS))
def test_each_detector_hears_a_real_word_and_not_a_quiet_room(name: str) -> None:
    if not DETECTORS[name].check():
        pytest.skip(f"{name} is not installed")
    assert _speech_share(name, QUIET) < 0.05
    assert _speech_share(name, np.concatenate([QUIET, WORD])[16000:]) > 0.3


def test_the_default_is_the_first_installed_of_the_measured_order() -> None:
    first = next(n for n in PREFERENCE if DETECTORS[n].check())
    assert open_detector().name == first == Endpointer().detector.name
    assert open_detector("silero:0.3").threshold == pytest.approx(0.3)  # type: ignore[attr-defined]


def test_the_noise_floor_follows_a_room_that_gets_loud() -> None:
    # a quiet room, then a loud steady one: the floor rises to it within its 3 s window
    rng = np.random.default_rng(1)
    loud = rng.normal(0, 2000, 5 * 16000)
    ep = Endpointer()
    samples = np.clip(np.concatenate([QUIET, loud]), -32768, 32767).astype(np.int16)
    events = []
    for i in range(0, len(samples), 320):
        events += ep.push(samples[i : i + 320])
    assert ep.floor_db > 60  # 20 * log10(2000) = 66 dB
    long_ones = [e for e in events if isinstance(e, SpeechEnded) and e.utterance.end_s
                 - e.utterance.start_s > 3.9]  # fmt: skip
    assert long_ones == []  # no utterance ran to the 4 s cut on steady noise
