"""Bad microphone input: muted, clipping, unplugged. A spoken notice, nothing acted on, resumed."""

from __future__ import annotations

import numpy as np

from app.voice.commands import IntensityLevel, Navigate
from app.voice.health import InputHealth
from app.voice.listener import VoiceListener
from app.voice.recognizer import CommandRecognizer, Heard
from drivers.audio_in import ArraySource
from drivers.speech.base import RecordingSpeech
from tests.unit.voice.test_listener import FIVE, RIGHT, run

ROOM = np.random.default_rng(1).normal(0, 30, 16000).astype(np.int16)


def _clipped(seconds: float) -> np.ndarray:
    # an overdriven input: a loud hum squared off at full scale
    t = np.arange(int(16000 * seconds)) / 16000
    return np.clip(60000 * np.sin(2 * np.pi * 180 * t), -32768, 32767).astype(np.int16)


def test_muted_input_is_announced_once_and_listening_resumes(
    recognizer: CommandRecognizer,
) -> None:
    stream = np.concatenate([RIGHT, np.zeros(2 * 16000, np.int16), ROOM, FIVE, ROOM])
    got, speech, listener = run(stream, recognizer, always_listening=True)
    assert listener.notices == ["Microphone silent.", "Microphone restored."]
    assert "Microphone silent." in speech.texts and "Microphone restored." in speech.texts
    assert [h.action for h in got] == [Navigate("right"), IntensityLevel(5)]


def test_clipping_is_announced_and_nothing_is_decoded_from_it(
    recognizer: CommandRecognizer,
) -> None:
    stream = np.concatenate([ROOM, _clipped(1.5), ROOM, FIVE, ROOM])
    got, _, listener = run(stream, recognizer, always_listening=True)
    assert listener.notices == ["Microphone overloaded.", "Microphone restored."]
    assert [h.action for h in got] == [IntensityLevel(5)]


class UnpluggedSource(ArraySource):
    """A recording whose device vanishes after ``fail_at`` samples and comes back on restart."""

    def __init__(self, samples: np.ndarray, fail_at: int, failures: int) -> None:
        super().__init__(samples, realtime=False)
        self.fail_at, self.failures, self.restarts = fail_at, failures, 0

    def start(self) -> None:
        if self.started_at is not None:
            self.restarts += 1
            self._closed.clear()  # plugged back in: the listener closed and reopens it
        super().start()

    def read(self, timeout_s: float = 0.1) -> np.ndarray | None:
        if self.position >= self.fail_at and self.restarts < self.failures:
            raise OSError("PortAudio: device unavailable")
        return super().read(timeout_s)


def test_an_unplugged_microphone_is_announced_and_listening_resumes(
    recognizer: CommandRecognizer,
) -> None:
    stream = np.concatenate([RIGHT, ROOM, ROOM, FIVE, ROOM])
    source = UnpluggedSource(stream, fail_at=len(RIGHT) + 8000, failures=3)
    got: list[Heard] = []
    speech = RecordingSpeech()
    listener = VoiceListener(
        source, got.append, speech=speech, recognizer=recognizer, always_listening=True,
        retry_s=0.01,
    )  # fmt: skip
    listener.start()
    listener.join(30)
    listener.close()
    assert source.restarts == 3
    assert listener.notices == ["Microphone lost.", "Microphone restored."]
    assert [h.action for h in got] == [Navigate("right"), IntensityLevel(5)]


def test_health_states_follow_the_blocks() -> None:
    health = InputHealth()
    block = ROOM[:320]
    assert health.push(block) is None and health.usable
    notices = [health.push(np.zeros(320, np.int16)) for _ in range(60)]
    assert [n.spoken for n in notices if n] == ["Microphone silent."]
    assert not health.usable
    notices = [health.push(block) for _ in range(20)]
    assert [n.spoken for n in notices if n] == ["Microphone restored."]
    assert health.lost() is not None and health.lost() is None  # said once
