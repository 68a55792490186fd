"""The follower on simulated readings of a real page: the words a reader would be given, in
order, and the cues that guide the finger."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vision.follow import (
    DRIFT_ABOVE,
    DRIFT_BELOW,
    LINE_END,
    LOST,
    NEXT_LINE,
    RECOVERED,
    WORD,
    Follower,
)
from vision.page_model import PageModel
from vision.synth import RenderSettings, SimulatedFingertip, TrajectorySettings
from vision.synth.evaluate import in_order_matches, run_simulated, score


def _read(page: np.ndarray, model: PageModel, **trajectory: object):  # type: ignore[no-untyped-def]
    return run_simulated(page, model, TrajectorySettings(**trajectory), RenderSettings())  # type: ignore[arg-type]


def test_the_words_of_three_lines_come_out_in_order(
    phototest_page: np.ndarray, phototest_model: PageModel
) -> None:
    run = _read(phototest_page, phototest_model, max_lines=3)
    said = [e.text for e in run.emitted]
    truth = [phototest_model.words[w].text for w in run.word_sequence]
    assert said == truth
    kinds = [e.kind for e in run.events]
    assert kinds.count(LINE_END) == 3
    assert kinds.count(NEXT_LINE) == 2
    # each line end is said after that line's last word and before the next line's first
    last_of_line0 = phototest_model.lines[0].word_ids[-1]
    i_last = next(i for i, e in enumerate(run.events) if e.word_id == last_of_line0)
    i_end = kinds.index(LINE_END)
    i_next = kinds.index(NEXT_LINE)
    assert i_last < i_end < i_next
    assert run.events[i_next].line == 1


def test_drifting_off_the_line_is_a_cue_not_a_line_change(
    phototest_page: np.ndarray, phototest_model: PageModel
) -> None:
    run = _read(phototest_page, phototest_model, max_lines=2, drift_frac=0.45)
    kinds = [e.kind for e in run.events]
    assert DRIFT_ABOVE in kinds or DRIFT_BELOW in kinds
    said = [e.word_id for e in run.emitted]
    assert said == run.word_sequence  # no word of the neighbouring lines slipped in


def test_a_return_sweep_announces_nothing_backwards(
    phototest_page: np.ndarray, phototest_model: PageModel
) -> None:
    run = _read(phototest_page, phototest_model, max_lines=4, sweep_s=0.9, lift_every_lines=0)
    said = [e.word_id for e in run.emitted]
    assert said == sorted(said)  # reading order only: the sweeps back were silent


def test_losing_the_page_and_finding_it_again(
    phototest_page: np.ndarray, phototest_model: PageModel
) -> None:
    sim = SimulatedFingertip(phototest_page, phototest_model, TrajectorySettings(max_lines=2))
    follower = Follower(phototest_model)
    events = []
    covered = np.full((240, 320, 3), 12, np.uint8)  # the lens covered for a second
    for frame in sim:
        image = covered if 60 <= frame.index < 90 else frame.image
        events += follower.process(image, frame.t_s, frame.index)
    kinds = [e.kind for e in events]
    assert LOST in kinds and RECOVERED in kinds
    assert kinds.index(LOST) < kinds.index(RECOVERED)
    lost_at = next(e for e in events if e.kind == LOST)
    assert 60 <= lost_at.frame_index <= 75  # said within half a second
    assert follower.stats.dropped["dark"] == 30
    said = [e.word_id for e in events if e.kind == WORD]
    assert len(in_order_matches(sim.word_sequence, said)) >= len(sim.word_sequence) - 2


def test_unsure_words_are_read_again_from_the_close_view_once(
    phototest_page: np.ndarray, phototest_model: PageModel
) -> None:
    words = list(phototest_model.words)
    target = 4  # "of"
    words[target] = dataclasses.replace(words[target], text="ot", conf=40.0)
    unsure = dataclasses.replace(phototest_model, words=words)
    crops = []

    def reader(crop: np.ndarray) -> tuple[str, float]:
        crops.append(crop)
        return "of", 91.0

    sim = SimulatedFingertip(phototest_page, unsure, TrajectorySettings(max_lines=1))
    follower = Follower(unsure, word_reader=reader)
    events = []
    for frame in sim:
        events += follower.process(frame.image, frame.t_s, frame.index)
    said = [e for e in events if e.kind == WORD and e.word_id == target]
    assert [(e.text, e.source) for e in said] == [("of", "close_view")]
    assert len(crops) == 1
    crop = crops[0]
    assert crop.shape[0] >= 32 and crop.shape[1] > crop.shape[0]  # a word-shaped, readable crop
    others = [e for e in events if e.kind == WORD and e.word_id != target]
    assert all(e.source == "page" for e in others)


@pytest.mark.parametrize("junk", [None, "frame", np.zeros(5), np.full((240, 320), np.nan)])
def test_junk_frames_never_raise(phototest_model: PageModel, junk: object) -> None:
    follower = Follower(phototest_model)
    assert follower.process(junk, 0.0) == []
    assert sum(follower.stats.dropped.values()) == 1


def test_the_score_counts_hits_and_false_words(
    phototest_page: np.ndarray, phototest_model: PageModel
) -> None:
    assert in_order_matches([1, 2, 3, 4], [1, 3, 2, 4]) in (
        [(0, 0), (1, 2), (3, 3)],
        [(0, 0), (2, 1), (3, 3)],
    )
    run = _read(phototest_page, phototest_model, max_lines=2)
    figures = score(run)
    assert figures["hit_rate"] == 1.0 and figures["false_word_rate"] == 0.0
    assert figures["localisation_error_px"] < 2.0
    assert 0 <= figures["latency_ms"] < 100


def test_a_slow_return_sweep_still_starts_each_line_at_its_first_word(
    phototest_page: np.ndarray, phototest_model: PageModel
) -> None:
    # a slow sweep back slows down over the next line's first words on its way to the start:
    # they must not be said then (the line's first word would be "going back" and lost)
    run = _read(phototest_page, phototest_model, max_lines=4, sweep_s=2.5, lift_every_lines=0)
    said = [e.word_id for e in run.emitted]
    assert said == run.word_sequence
