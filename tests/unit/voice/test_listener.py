"""The listener: push-to-talk, always listening, stop with priority, confirmations spoken."""

from __future__ import annotations

import threading
import time

import numpy as np

from app.voice.commands import EmergencyStop, IntensityLevel, Navigate, action_for
from app.voice.listener import VoiceListener
from app.voice.recognizer import CommandRecognizer, Decision, Heard
from drivers.audio_in import ArraySource
from drivers.speech.base import RecordingSpeech, Utterance
from tests.conftest import DATA
from tests.unit.voice.conftest import read_wav

COMMANDS = DATA / "speech" / "commands"
STOP = read_wav(COMMANDS / "stop" / "audio_05-08-23-41-20-3551ofqj54a.wav")
RIGHT = read_wav(COMMANDS / "right" / "audio_05-09-12-48-27-103xlsg5p_4.wav")
FIVE = read_wav(COMMANDS / "five" / "audio_05-08-23-27-46-575qw_raep5.wav")
GAP = np.zeros(8000, np.int16)


class SpeakingSpeech(RecordingSpeech):
    """A speech output that is always busy talking (wait() never finishes)."""

    def wait(self, timeout_s: float | None = None) -> bool:
        return False


def run(samples: np.ndarray, recognizer: CommandRecognizer, **kwargs: object) -> tuple:
    got: list[Heard] = []
    speech = kwargs.pop("speech", None) or RecordingSpeech()
    listener = VoiceListener(
        ArraySource(samples, realtime=False), got.append, speech=speech, recognizer=recognizer,
        **kwargs,  # type: ignore[arg-type]
    )  # fmt: skip
    listener.start()
    listener.join(30)
    listener.close()
    return got, speech, listener


def test_always_listening_delivers_each_command_and_confirms_it(
    recognizer: CommandRecognizer,
) -> None:
    got, speech, _ = run(np.concatenate([RIGHT, GAP, FIVE]), recognizer, always_listening=True)
    assert [h.action for h in got] == [Navigate("right"), IntensityLevel(5)]
    assert speech.texts == ["Level 5."]  # navigation has no spoken confirmation of its own


def test_push_to_talk_ignores_commands_without_the_key_but_never_stop(
    recognizer: CommandRecognizer,
) -> None:
    got, speech, listener = run(np.concatenate([FIVE, GAP, STOP]), recognizer)
    assert [h.action for h in got] == [EmergencyStop()]
    assert [h.action for h in listener.ignored] == [IntensityLevel(5)]
    assert speech.texts == ["Stimulation off."]


def test_push_to_talk_window_lets_one_command_through(recognizer: CommandRecognizer) -> None:
    got: list[Heard] = []
    listener = VoiceListener(
        ArraySource(np.concatenate([FIVE, GAP, RIGHT]), realtime=False),
        got.append, recognizer=recognizer, speech=RecordingSpeech(),
    )  # fmt: skip
    listener.push_to_talk()
    listener.start()
    listener.join(30)
    listener.close()
    assert [h.action for h in got] == [IntensityLevel(5)]  # the window closed after one command


def test_stop_is_heard_while_the_app_speaks_and_silences_it(
    recognizer: CommandRecognizer,
) -> None:
    speech = SpeakingSpeech()
    got, _, listener = run(
        np.concatenate([FIVE, GAP, STOP]), recognizer, speech=speech, always_listening=True
    )
    assert [h.action for h in got] == [EmergencyStop()]
    assert [h.action for h in listener.ignored] == [IntensityLevel(5)]  # echo guard
    assert speech.stopped >= 1


def test_stop_reaches_the_callback_before_speech_is_touched(
    recognizer: CommandRecognizer,
) -> None:
    order: list[str] = []

    class OrderSpeech(RecordingSpeech):
        def stop(self) -> None:
            order.append("speech.stop")

        def speak(self, text: str, interrupt: bool = True) -> Utterance:
            order.append("speak")
            return super().speak(text, interrupt)

    listener = VoiceListener(
        ArraySource(STOP, realtime=False),
        lambda h: order.append(h.action.action),
        speech=OrderSpeech(), recognizer=recognizer,
    )  # fmt: skip
    listener.start()
    listener.join(30)
    listener.close()
    assert order == ["stop", "speech.stop", "speak"]


def test_confirmations_never_contain_the_stop_word() -> None:
    from app.voice.commands import PHRASES

    for action in set(PHRASES.values()):
        assert "stop" not in action.spoken().lower(), action


def test_close_ends_the_thread_on_an_endless_source(recognizer: CommandRecognizer) -> None:
    from drivers.audio_in import NullSource

    listener = VoiceListener(NullSource(), lambda h: None, recognizer=recognizer)
    listener.start()
    listener.close()
    assert not any(t.name == "voice-listener" and t.is_alive() for t in threading.enumerate())


def test_a_stream_of_every_real_word_never_resumes_or_raises() -> None:
    # one recording of each word in a row, with a quiet room between them, into a fresh
    # listener: measured, a "front" here was once heard as "stronger" (now below the margin
    # for raising) and every "stop" must come out as a stop
    from app.voice.recognizer import raises_or_resumes

    rng = np.random.default_rng(0)
    words = sorted(p.name for p in COMMANDS.iterdir())
    parts = [rng.normal(0, 30, 16000)]
    for word in words:
        parts += [read_wav(sorted((COMMANDS / word).glob("*.wav"))[0]), rng.normal(0, 30, 16000)]
    stream = np.clip(np.concatenate(parts), -32768, 32767).astype(np.int16)
    got, _, _ = run(stream, CommandRecognizer(), always_listening=True)
    assert not any(raises_or_resumes(h.action) for h in got), [h.text for h in got]
    assert [h.action for h in got].count(EmergencyStop()) == 1
    # measured 7 of the 10 ("left" heard as "yes"; "one", "two" and "front" dropped)
    assert len(got) >= 7, [h.text for h in got]


class FixedRecognizer(CommandRecognizer):
    """Hears one fixed phrase in every utterance (no decoder): the early end depends on it."""

    def __init__(self, text: str) -> None:
        self.text = text
        self.decoded: list[int] = []
        self.answers: list[bool] = []

    def decode(self, samples: np.ndarray, answers: bool = False) -> Decision:
        self.decoded.append(len(samples))
        self.answers.append(answers)
        return Decision(self.text, action_for(self.text), -1.0, None)


def _two_words_90_ms_apart() -> np.ndarray:
    quiet = np.random.default_rng(0).normal(0, 30, 16000).astype(np.int16)
    return np.concatenate([quiet, RIGHT, quiet[:1440], FIVE, quiet])


def test_a_complete_command_ends_after_a_short_pause() -> None:
    got, _, _ = run(_two_words_90_ms_apart(), FixedRecognizer("next"), always_listening=True)
    assert [h.text for h in got] == ["next", "next"]  # two utterances: the pause ended the first


def test_a_command_that_starts_a_longer_phrase_waits_for_the_whole_hang_over() -> None:
    # "go" may be the start of "go up" or "go back": the same 90 ms pause does not end it
    got, _, _ = run(_two_words_90_ms_apart(), FixedRecognizer("go"), always_listening=True)
    assert [h.text for h in got] == ["go"]


def test_answers_are_listened_for_only_while_a_question_waits(
    espeak,
    tts_recognizer: CommandRecognizer,  # type: ignore[no-untyped-def]
) -> None:
    from app.voice.commands import Answer

    yes = espeak("yes")
    got, _, listener = run(yes, tts_recognizer, always_listening=True)
    assert not any(isinstance(h.action, Answer) for h in got)
    asked: list[Heard] = []
    listener = VoiceListener(
        ArraySource(yes, realtime=False), asked.append, recognizer=tts_recognizer,
        always_listening=True,
    )  # fmt: skip
    listener.expect_answer()
    listener.start()
    listener.join(30)
    listener.close()
    assert [h.action for h in asked] == [Answer(True)]
    assert listener.answers_expected


def test_each_decode_is_asked_for_the_current_question_state() -> None:
    fixed = FixedRecognizer("next")
    listener = VoiceListener(
        ArraySource(_two_words_90_ms_apart(), realtime=False), lambda h: None,
        recognizer=fixed, always_listening=True,
    )  # fmt: skip
    listener.expect_answer(True)
    listener.start()
    listener.join(30)
    listener.close()
    assert fixed.answers and all(fixed.answers)
    fixed = FixedRecognizer("next")
    run(_two_words_90_ms_apart(), fixed, always_listening=True)
    assert fixed.answers and not any(fixed.answers)


def test_each_delivered_command_has_the_timing_of_its_decode(
    recognizer: CommandRecognizer,
) -> None:
    before = time.monotonic()
    got, _, listener = run(np.concatenate([RIGHT, GAP, FIVE]), recognizer, always_listening=True)
    assert len(got) == 2 and len(listener.decode_timings) == 2
    for timing, delivered in zip(listener.decode_timings, listener.delivered_at, strict=True):
        assert before <= timing.started_at <= timing.finished_at <= delivered
        assert 0.0 < timing.cpu_ms < 2000.0  # a real decode ran on the worker (not zero)
