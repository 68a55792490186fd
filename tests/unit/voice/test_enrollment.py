"""Enrollment: the reader's takes as templates, DTW's opinion, combining it with the decoder,
and the takes stored in the profile's database."""

from __future__ import annotations

import math
import os
import stat

import numpy as np
import pytest

from app.voice.commands import EmergencyStop, IntensityStep, Navigate, Resume
from app.voice.enroll import enroll, self_check, spoken_part
from app.voice.recognizer import Decision
from app.voice.templates import (
    Opinion,
    Template,
    TemplateSet,
    combine,
    dtw_distance,
    mel_power,
)
from profiles.db import connect
from profiles.errors import InvalidSetting, ProfileNotFound
from profiles.store import ProfileStore
from profiles.voice_templates import VoiceTemplateStore
from tests.conftest import DATA
from tests.unit.voice.conftest import read_wav

COMMANDS = DATA / "speech" / "commands"
WORDS = ("stop", "left", "right", "five")


def _takes(word: str) -> list[np.ndarray]:
    return [read_wav(p) for p in sorted((COMMANDS / word).glob("*.wav"))]


def test_dtw_finds_a_word_inside_a_longer_cut() -> None:
    left = mel_power(_takes("left")[0])
    room = np.random.default_rng(1).normal(0, 30, 8000).astype(np.int16)
    padded = np.concatenate([room, _takes("left")[1], room])
    from app.voice.templates import _log_cepstra

    near = dtw_distance(_log_cepstra(left), _log_cepstra(mel_power(padded, trim=False)))
    far = dtw_distance(
        _log_cepstra(mel_power(_takes("five")[0])), _log_cepstra(mel_power(padded, trim=False))
    )
    assert near < far
    assert dtw_distance(np.zeros((0, 12)), np.ones((5, 12))) == math.inf


def test_a_speakers_other_takes_recognise_each_take() -> None:
    # leave-one-out over the one-speaker recordings: 4 takes of each of 4 words
    takes = {w: _takes(w) for w in WORDS}
    right = 0
    for word, audios in takes.items():
        for i, audio in enumerate(audios):
            others = TemplateSet(
                Template(w, mel_power(spoken_part(a)))  # type: ignore[arg-type]
                for w, aa in takes.items()
                for j, a in enumerate(aa)
                if (w, j) != (word, i)
            )
            opinion = others.opinion(spoken_part(audio))  # type: ignore[arg-type]
            right += opinion.action == Template(word, np.zeros((1, 26))).action
    assert right >= 15  # of 16 (measured: 16)


def _decision(text: str | None, action: object, *candidates: str, margin: float = 0.0) -> Decision:
    return Decision(
        text, action, margin, None,  # type: ignore[arg-type]
        candidates=tuple((c, -1.0 - i) for i, c in enumerate(candidates)),
    )  # fmt: skip


def _opinion(action: object, ratio: float = 0.5) -> Opinion:
    return Opinion(action, 1.0, ratio, {})  # type: ignore[arg-type]


def test_a_raise_or_resume_needs_the_templates_to_agree() -> None:
    go = _decision("go", Resume(), "go", "stop")
    assert combine(go, _opinion(Resume())).action == Resume()
    assert combine(go, _opinion(Navigate("left"))).action is None
    up = _decision("up", IntensityStep(1), "up", "left")
    assert combine(up, _opinion(Navigate("left"))).action is None  # never moved to another


def test_the_templates_move_a_command_within_the_n_best_but_never_to_a_raise() -> None:
    left = _decision("left", Navigate("left"), "left", "right", "up")
    assert combine(left, _opinion(Navigate("right"))).action == Navigate("right")
    assert combine(left, _opinion(IntensityStep(1))).action is None
    assert combine(left, _opinion(Navigate("front"))).action is None  # not in the n-best


def test_stop_stands_and_a_stop_the_templates_hear_in_the_n_best_is_a_stop() -> None:
    stop = _decision("stop", EmergencyStop(), "stop", "go")
    assert combine(stop, _opinion(Resume())).action == EmergencyStop()
    rejected = _decision("go", None, "go", "stop", margin=2.0)
    assert combine(rejected, _opinion(EmergencyStop())).action == EmergencyStop()


def test_a_nearly_taken_command_is_rescued_only_when_the_templates_are_clear() -> None:
    near = _decision("left", None, "left", "back", margin=0.2)
    assert combine(near, _opinion(Navigate("left"), ratio=0.8)).action == Navigate("left")
    assert combine(near, _opinion(Navigate("left"), ratio=0.95)).action is None
    far = _decision("left", None, "left", "back", margin=0.5)
    assert combine(far, _opinion(Navigate("left"), ratio=0.8)).action is None
    go = _decision("go", None, "go", margin=0.0)
    assert combine(go, _opinion(Resume(), ratio=0.1)).action is None  # never a resume


def test_the_guided_flow_asks_again_when_it_hears_nothing() -> None:
    room = np.random.default_rng(2).normal(0, 20, 16000).astype(np.int16)
    audio = {"left": _takes("left"), "five": _takes("five")}
    prompts: list[str] = []

    def record(phrase: str, take: int, attempt: int) -> np.ndarray:
        if phrase == "five" and take == 2 and attempt == 1:
            return room  # the reader said nothing
        return audio[phrase][take - 1]

    takes = enroll(["left", "five"], record, prompts.append, takes=3)
    assert [(t.phrase, t.number) for t in takes] == [
        ("left", 1), ("left", 2), ("left", 3), ("five", 1), ("five", 2), ("five", 3)
    ]  # fmt: skip
    assert prompts[0] == "Say left. Take 1 of 3."
    assert "Nothing heard. Say five again." in prompts
    assert self_check(takes) == (6, 6)


def test_takes_are_stored_in_the_profile_private_and_replaced_whole(tmp_path) -> None:  # type: ignore[no-untyped-def]
    db = tmp_path / "fingereye.sqlite3"
    with ProfileStore.open(db) as profiles:
        profiles.create(profiles.new_profile("Ada"))
    mel = mel_power(_takes("left")[0])
    with VoiceTemplateStore.open(db) as store:
        assert store.replace("ada", [("left", mel), ("left", mel[:20]), ("five", mel)]) == 3
        loaded = store.load("Ada")
        assert [(t.phrase, t.take, t.mel.shape) for t in loaded] == [
            ("five", 1, mel.shape), ("left", 1, mel.shape), ("left", 2, (20, 26))
        ]  # fmt: skip
        assert np.array_equal(loaded[1].mel, mel)
        with pytest.raises(InvalidSetting):
            store.replace("Ada", [("stop", mel), ("go", np.full((3, 26), np.nan))])
        assert len(store.load("Ada")) == 3  # the failed replace left the old voice whole
        with pytest.raises(ProfileNotFound):
            store.replace("Bob", [("stop", mel)])
    assert stat.S_IMODE(os.stat(db).st_mode) == 0o600
    with ProfileStore.open(db) as profiles:
        profiles.delete("Ada")
    conn = connect(db)
    try:
        assert VoiceTemplateStore(conn).load("Ada") == []  # deleted with the profile
    finally:
        conn.close()


def test_the_app_uses_a_readers_voice_only_once_enrolled(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from app.voice.enroll import with_enrolled_voice
    from app.voice.templates import EnrolledRecognizer

    db = tmp_path / "fingereye.sqlite3"
    with ProfileStore.open(db) as profiles:
        profiles.create(profiles.new_profile("Ada"))
    decoder = object()
    assert with_enrolled_voice(decoder, db, "Ada") is decoder  # not enrolled: as it is
    assert with_enrolled_voice(None, db, "Ada") is None  # no microphone, no recogniser
    with VoiceTemplateStore.open(db) as store:
        store.replace("Ada", [("left", mel_power(_takes("left")[0]))])
    checked = with_enrolled_voice(decoder, db, "Ada")
    assert isinstance(checked, EnrolledRecognizer) and checked.recognizer is decoder
    assert len(checked.templates) == 1


def test_batched_dtw_gives_each_templates_own_distance() -> None:
    from app.voice.templates import _log_cepstra, dtw_distances

    templates = [_log_cepstra(mel_power(a)) for w in WORDS for a in _takes(w)[:2]]
    templates.append(np.zeros((0, 12)))  # an empty one stays inf
    heard = _log_cepstra(mel_power(_takes("right")[3], trim=False))
    together = dtw_distances(templates, heard)
    alone = [dtw_distance(t, heard) for t in templates]
    assert np.allclose(together[:-1], alone[:-1], rtol=0, atol=1e-9)
    assert together[-1] == math.inf
