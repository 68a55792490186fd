from __future__ import annotations

import numpy as np
import pytest

from app.voice import grammar
from app.voice.commands import PHRASES, action_for, is_complete, vocabulary
from app.voice.endpoint import Endpointer, SpeechEnded, SpeechPaused, SpeechStarted
from tests.conftest import DATA
from tests.unit.voice.conftest import read_wav


def test_every_word_has_a_pronunciation_and_the_grammar_names_every_phrase() -> None:
    assert all(grammar.pronunciations(w) for w in vocabulary())
    text = grammar.jsgf()
    assert all(phrase in text for phrase in PHRASES)
    assert "three(2) S AA R IY" in grammar.dictionary()


def test_garbage_has_no_command_word_and_no_sound_alike() -> None:
    garbage = set(grammar.garbage_words())
    assert len(garbage) > 150
    assert not garbage & set(vocabulary())
    for near in ("too", "write", "know", "let", "so"):  # two, right, no, left, stop/go
        assert near not in garbage


def test_action_for_normalises_and_rejects() -> None:
    assert action_for("  Stop   NOW ") == PHRASES["stop"]
    assert action_for("hello") is None


def _events(samples: np.ndarray, **kwargs: float) -> list[object]:
    ep = Endpointer(**kwargs)
    out: list[object] = []
    for i in range(0, len(samples), 320):
        out.extend(ep.push(samples[i : i + 320]))
    return out + ep.flush()


def test_an_utterance_is_found_with_its_times() -> None:
    word = read_wav(DATA / "speech" / "commands" / "two" / "audio_05-08-23-05-01-055em72yk1x.wav")
    quiet = np.random.default_rng(0).normal(0, 30, 16000).astype(np.int16)
    events = _events(np.concatenate([quiet, word, quiet]))
    kinds = [type(e) for e in events if type(e).__name__ != "SpeechContinues"]
    assert kinds[0] is SpeechStarted and kinds[-1] is SpeechEnded and SpeechPaused in kinds
    (end,) = [e for e in events if isinstance(e, SpeechEnded)]
    assert 1.0 <= end.utterance.start_s < end.utterance.end_s <= 1.0 + len(word) / 16000 + 0.05
    assert end.paused_samples is not None
    assert end.paused_samples < len(end.utterance.audio())


def test_a_click_is_not_an_utterance() -> None:
    quiet = np.random.default_rng(1).normal(0, 30, 16000)
    click = quiet.copy()
    click[8000:8480] += np.random.default_rng(2).normal(0, 8000, 480)  # 30 ms burst
    events = _events(np.clip(click, -32768, 32767).astype(np.int16))
    ended = [e for e in events if isinstance(e, SpeechEnded)]
    assert all(not e.utterance.samples for e in ended)  # emptied: nobody acts on it


def test_only_commands_no_longer_phrase_changes_are_complete() -> None:
    assert is_complete("stop") and is_complete("next") and is_complete("five")
    assert is_complete("Yes ") and is_complete("go up")
    assert not is_complete("go")  # "go up", "go back": a short pause must not cut them
    assert not is_complete("braille")  # "braille and audio"
    assert not is_complete("hello")  # not a command at all
    # "read faster" is often decoded as "repeat" + "faster": "repeat" waits the full pause
    assert not is_complete("repeat")


def test_ending_at_the_pause_gives_the_utterance_the_hang_over_would() -> None:
    word = read_wav(DATA / "speech" / "commands" / "two" / "audio_05-08-23-05-01-055em72yk1x.wav")
    quiet = np.random.default_rng(0).normal(0, 30, 16000).astype(np.int16)
    samples = np.concatenate([quiet, word, quiet])
    (full,) = [e for e in _events(samples) if isinstance(e, SpeechEnded)]
    ep = Endpointer()
    early: list[SpeechEnded] = []
    for i in range(0, len(samples), 160):
        for e in ep.push(samples[i : i + 160]):
            assert not isinstance(e, SpeechEnded)  # ended early, before the hang-over
        if ep.silence_s >= 0.07:
            early = [e for e in ep.end_pause() if isinstance(e, SpeechEnded)]
            break
    (cut,) = early
    assert cut.utterance.start_s == full.utterance.start_s
    assert cut.utterance.end_s == pytest.approx(full.utterance.end_s)
    assert cut.paused_samples == full.paused_samples
    assert not ep.in_speech and ep.silence_s == 0.0
    assert ep.end_pause() == []  # nothing to end outside an utterance


def test_answers_are_only_in_the_grammar_asked_for() -> None:
    from app.voice.commands import is_answer, phrases

    answers = {p for p, a in PHRASES.items() if is_answer(a)}
    assert answers == {"yes", "yes please", "no", "no thanks", "cancel"}
    assert set(phrases(answers=True)) == set(PHRASES)
    assert set(phrases(answers=False)) == set(PHRASES) - answers
    reading = grammar.jsgf(answers=False).split("<command> =")[1].split(";")[0]
    assert "yes" not in reading and "cancel" not in reading and "| no |" not in f"| {reading} |"
    assert "left" in reading and "stop" in reading
    # the garbage words are the same in both, so rejection does not move with the question
    assert grammar.jsgf(answers=False).split("<garbage>")[1] == grammar.jsgf().split("<garbage>")[1]


def _room_noise(like: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """Noise with the spectrum and level of a recording's first 200 ms (before the speaker)."""
    lead = like[:3200].astype(np.float64)
    lead -= lead.mean()
    shape = np.abs(np.fft.rfft(lead * np.hanning(len(lead))))
    white = np.fft.rfft(rng.normal(0, 1, n))
    bins = np.interp(np.linspace(0, 1, len(white)), np.linspace(0, 1, len(shape)), shape)
    noise = np.fft.irfft(white * bins, n)
    return noise * (lead.std() / max(noise.std(), 1e-9))


def test_in_a_loud_room_an_utterance_ends_soon_after_the_word() -> None:
    # was a known limit: the floor was learnt only from frames the detector called silence, so
    # in a loud room it never reached the room; now it is learnt from every frame
    # the recording's own room noise (~20 dB below the speech) before and after it, as in a
    # room whose noise goes on between commands
    word = read_wav(DATA / "speech" / "commands" / "two" / "audio_05-08-23-05-01-055em72yk1x.wav")
    rng = np.random.default_rng(0)
    samples = np.concatenate([_room_noise(word, 16000, rng), word, _room_noise(word, 32000, rng)])
    events = _events(np.clip(samples, -32768, 32767).astype(np.int16))
    ended = [e for e in events if isinstance(e, SpeechEnded) and e.utterance.samples]
    assert ended, "no utterance"
    assert ended[0].utterance.end_s <= (16000 + len(word)) / 16000 + 0.5
