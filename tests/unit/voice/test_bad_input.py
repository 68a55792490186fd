"""Bad microphone input (muted, clipping, unplugged) and levels confirmed by a spoken "yes"."""

from __future__ import annotations

import numpy as np

from app.voice.commands import EmergencyStop, IntensityLevel, Navigate, action_for
from app.voice.health import InputHealth
from app.voice.listener import VoiceListener
from app.voice.recognizer import CommandRecognizer, Decision, Heard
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


class SequenceRecognizer(CommandRecognizer):
    """Hears the given phrases in turn, one per utterance (no decoder), and records the asks."""

    def __init__(self, *texts: str) -> None:
        self.texts = list(texts)
        self.answers: list[bool] = []

    def decode(self, samples: np.ndarray, answers: bool = False) -> Decision:
        self.answers.append(answers)
        text = self.texts.pop(0) if self.texts else "hello"
        return Decision(text, action_for(text), -1.0, None)


def _two_utterances() -> np.ndarray:
    return np.concatenate([ROOM, RIGHT, ROOM, FIVE, ROOM])


def test_a_level_above_the_comfort_middle_waits_for_a_spoken_yes() -> None:
    rec = SequenceRecognizer("eight", "yes")
    got, speech, listener = run(
        _two_utterances(), rec, always_listening=True, complete_hangover_s=9
    )
    assert [h.action for h in got] == [IntensityLevel(8)]  # only after the "yes"
    assert listener.prompts == ["Level 8, confirm?"]
    assert speech.texts == ["Level 8, confirm?", "Level 8."]
    assert rec.answers[-1] is True  # the "yes" was listened for
    assert listener.answers_expected is False  # and the question is over


def test_no_leaves_the_level_unchanged_and_a_middle_level_needs_no_question() -> None:
    got, speech, _ = run(
        _two_utterances(), SequenceRecognizer("nine", "no"), always_listening=True,
        complete_hangover_s=9,
    )  # fmt: skip
    assert got == [] and speech.texts == ["Level 9, confirm?", "Unchanged."]
    got, _, listener = run(
        _two_utterances(), SequenceRecognizer("five", "four"), always_listening=True,
        complete_hangover_s=9,
    )  # fmt: skip
    assert [h.action for h in got] == [IntensityLevel(5), IntensityLevel(4)]
    assert listener.prompts == []


def test_stop_while_a_level_waits_for_its_yes_is_acted_on_and_the_level_dropped() -> None:
    got, _, _ = run(
        _two_utterances(), SequenceRecognizer("ten", "stop"), always_listening=True,
        complete_hangover_s=9,
    )  # fmt: skip
    assert [h.action for h in got] == [EmergencyStop()]
