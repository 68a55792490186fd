"""Voice commands from real speech (the shared recordings) and from espeak-ng phrases."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from app.voice.commands import (
    PHRASES,
    Answer,
    EmergencyStop,
    IntensityLevel,
    IntensityStep,
    Navigate,
    Resume,
    SetOutputMode,
    is_answer,
)
from app.voice.recognizer import CommandRecognizer, decode_audio, raises_or_resumes
from tests.conftest import DATA
from tests.unit.voice.conftest import read_wav

COMMANDS = DATA / "speech" / "commands"
RECORDINGS = sorted(COMMANDS.glob("*/*.wav"))
# Measured misrecognitions of this accented, clipped speaker (docs/voice.md). Strict: if one
# starts passing, the test says so and the entry must go. (Empty since answers left the reading
# grammar: "left/...469bjhey9vx" had been heard as "yes".)
KNOWN_MISSES: dict[str, str] = {}
STOPS = sorted((COMMANDS / "stop").glob("*.wav"))
EXPECTED = {
    "stop": EmergencyStop(),
    "left": Navigate("left"),
    "right": Navigate("right"),
    "back": Navigate("back"),
    "front": Navigate("front"),
    "one": IntensityLevel(1),
    "two": IntensityLevel(2),
    "three": IntensityLevel(3),
    "four": IntensityLevel(4),
    "five": IntensityLevel(5),
}


def _param(path: Path) -> object:
    key = f"{path.parent.name}/{path.name}"
    marks = (
        [pytest.mark.xfail(strict=True, reason=KNOWN_MISSES[key])] if key in KNOWN_MISSES else []
    )
    return pytest.param(path, id=key, marks=marks)


def test_the_shared_recordings_are_there() -> None:
    assert len(RECORDINGS) == 40


@pytest.mark.parametrize("path", [_param(p) for p in RECORDINGS])
def test_each_real_recording_decodes_to_its_word(path: Path, recognizer: CommandRecognizer) -> None:
    heard = decode_audio(read_wav(path), recognizer)
    word = path.parent.name
    assert [h.text for h in heard] == [word]
    assert heard[0].action == EXPECTED[word]
    assert 0.0 <= heard[0].start_s < heard[0].end_s <= len(read_wav(path)) / 16000 + 0.01


@pytest.mark.parametrize("path", [_param(p) for p in RECORDINGS])
def test_a_fresh_decoder_hears_each_real_recording(path: Path) -> None:
    # as `fingereye voice --wav FILE` does: a new decoder for the one utterance (3 of the 4
    # "stop" files were heard as "go" before a first utterance primed the noise statistics,
    # and two "left" as "yes" while answers were in the reading grammar)
    heard = decode_audio(read_wav(path), CommandRecognizer())
    assert [(h.text, h.action) for h in heard] == [(path.parent.name, EXPECTED[path.parent.name])]


def test_answers_are_heard_only_while_a_question_waits(
    espeak,
    tts_recognizer: CommandRecognizer,  # type: ignore[no-untyped-def]
) -> None:
    for phrase, yes in (("yes", True), ("no", False), ("cancel", False)):
        audio = espeak(phrase)
        asked = decode_audio(audio, tts_recognizer, answers=True)
        assert [h.action for h in asked] == [Answer(yes)], (phrase, asked)
        reading = decode_audio(audio, tts_recognizer)
        assert not any(isinstance(h.action, Answer) for h in reading), (phrase, reading)
    # and the commands stay heard while a question waits
    heard = decode_audio(espeak("stop"), tts_recognizer, answers=True)
    assert [h.action for h in heard] == [EmergencyStop()]


def test_a_real_left_is_not_taken_for_an_answer_while_reading(
    recognizer: CommandRecognizer,
) -> None:
    # the recording that was heard as "yes" (0.03 behind it in the n-best) is "left" while
    # reading; with a question waiting "yes" is in the search again and may still win there
    path = COMMANDS / "left" / "audio_05-09-12-47-14-469bjhey9vx.wav"
    assert [h.text for h in decode_audio(read_wav(path), recognizer)] == ["left"]


def test_a_decision_is_the_same_every_time(recognizer: CommandRecognizer) -> None:
    # the dither is fixed: a near-tie must not flip between runs of the same audio
    stop = read_wav(STOPS[0])
    fresh = [CommandRecognizer().decode(stop) for _ in range(2)]
    assert fresh[0] == fresh[1] and fresh[0].action == EmergencyStop()


def test_no_real_stop_is_heard_as_resuming_or_raising(recognizer: CommandRecognizer) -> None:
    for path in STOPS:
        for rec in (recognizer, CommandRecognizer()):
            heard = decode_audio(read_wav(path), rec)
            assert not any(raises_or_resumes(h.action) for h in heard), (path.name, heard)


def test_go_forward_raw(recognizer: CommandRecognizer) -> None:
    samples = np.fromfile(DATA / "speech" / "goforward.raw", dtype="<i2")
    heard = decode_audio(samples, recognizer)
    assert [(h.text, h.action) for h in heard] == [("go forward", Navigate("next"))]
    assert heard[0].start_s > 0.3 and heard[0].end_s < len(samples) / 16000


@pytest.mark.parametrize(
    ("phrase", "action"),
    [
        ("stop", EmergencyStop()),
        pytest.param(
            "go",
            Resume(),
            marks=pytest.mark.xfail(strict=True, reason="espeak-ng's 'go' is heard as 'two'"),
        ),
        pytest.param(
            "up",
            IntensityStep(+1),
            marks=pytest.mark.xfail(
                strict=True,
                reason="espeak-ng's 'up' misses the stricter margin for raising (or is 'both')",
            ),
        ),
        ("weaker", IntensityStep(-1)),
        pytest.param(
            "stronger",
            IntensityStep(+1),
            marks=pytest.mark.xfail(
                strict=True,
                reason="espeak-ng's clean 'stronger' comes with a one-entry n-best: nothing to "
                "compare it with, so no raise (the lone-hypothesis rule; docs/voice.md)",
            ),
        ),
        ("braille", SetOutputMode("braille")),
        ("both", SetOutputMode("both")),
        ("repeat", PHRASES["repeat"]),
        ("next", Navigate("next")),
        ("left", Navigate("left")),
        ("right", Navigate("right")),
        ("seven", IntensityLevel(7)),
        ("ten", IntensityLevel(10)),
        pytest.param(
            "intensity up",
            IntensityStep(+1),
            marks=pytest.mark.xfail(
                strict=True, reason="a one-entry n-best, as 'stronger' (docs/voice.md)"
            ),
        ),
        ("level five", IntensityLevel(5)),
        ("emergency stop", EmergencyStop()),
        ("speed up", PHRASES["faster"]),
    ],
)
def test_espeak_phrases_decode_to_their_action(
    phrase: str,
    action: object,
    espeak,
    tts_recognizer: CommandRecognizer,  # type: ignore[no-untyped-def]
) -> None:
    heard = decode_audio(espeak(phrase), tts_recognizer)
    assert [h.action for h in heard] == [action], [h.text for h in heard]


def test_most_of_the_vocabulary_is_understood_from_espeak(
    espeak,
    tts_recognizer: CommandRecognizer,  # type: ignore[no-untyped-def]
) -> None:
    right = sum(
        [h.action for h in decode_audio(espeak(p), tts_recognizer, answers=is_answer(a))] == [a]
        for p, a in PHRASES.items()
    )
    # measured 79 of 102 (docs/voice.md; 85 before the stricter margin for raising commands),
    # 74 with the lone-hypothesis and lead rules for raising (espeak-ng's clean raises come
    # with one-entry n-best lists); synthetic speech is the acoustic model's weak spot
    assert right / len(PHRASES) >= 0.70, f"{right} of {len(PHRASES)}"


@pytest.mark.parametrize(
    "sentence",
    [
        "hello how are you today",
        "open the door",
        "hello",
        "what time is it",
        "where is the station",
        "my name is Anna",
        "computer",
        "telephone",
        "tomorrow",
        "banana",
        "table",
        "the weather is nice",
        "thank you very much",
        "open the door",
    ],
)
def test_out_of_vocabulary_speech_gives_no_command(
    sentence: str,
    espeak,
    tts_recognizer: CommandRecognizer,  # type: ignore[no-untyped-def]
) -> None:
    assert decode_audio(espeak(sentence), tts_recognizer) == []


def test_out_of_vocabulary_speech_never_resumes_or_raises(
    espeak,
    tts_recognizer: CommandRecognizer,  # type: ignore[no-untyped-def]
) -> None:
    from benchmarks.voice_accuracy import OUT_OF_VOCABULARY

    for sentence in OUT_OF_VOCABULARY:
        heard = decode_audio(espeak(sentence), tts_recognizer)
        assert not any(raises_or_resumes(h.action) for h in heard), (sentence, heard)


def test_silence_and_noise_give_no_command(recognizer: CommandRecognizer) -> None:
    rng = np.random.default_rng(7)
    n = 3 * 16000
    t = np.arange(n) / 16000
    signals = {
        "digital silence": np.zeros(n),
        "quiet room": rng.normal(0, 30, n),
        "white noise": rng.normal(0, 2000, n),
        "rumble": np.convolve(rng.normal(0, 3000, n), np.ones(16) / 16, mode="same"),
        "mains hum": 3000 * np.sin(2 * np.pi * 50 * t),
    }
    for name, signal in signals.items():
        samples = np.clip(signal, -32768, 32767).astype(np.int16)
        assert decode_audio(samples, recognizer) == [], name


def test_commands_in_a_stream_keep_their_times(recognizer: CommandRecognizer) -> None:
    gap = np.zeros(16000, np.int16)
    a = read_wav(COMMANDS / "right" / "audio_05-09-12-48-27-103xlsg5p_4.wav")
    b = read_wav(COMMANDS / "five" / "audio_05-08-23-27-46-575qw_raep5.wav")
    heard = decode_audio(np.concatenate([a, gap, b]), recognizer)
    assert [h.text for h in heard] == ["right", "five"]
    assert heard[0].end_s <= len(a) / 16000 + 0.05
    assert heard[1].start_s >= (len(a) + len(gap)) / 16000 - 0.3
