"""`fingereye follow` and `fingereye bench follow` as a user runs them."""

from __future__ import annotations

import json
from pathlib import Path

import cv2

from tests.cli_helpers import fingereye
from tests.conftest import SCANS

PAGE = str(SCANS / "phototest.tif")
LINE_1 = ["This", "is", "a", "lot", "of", "12", "point", "text", "to", "test", "the"]
LINE_2 = ["ocr", "code", "and", "see", "if", "it", "works", "on", "all", "types"]


def _events(out: str) -> list[dict[str, object]]:
    return [json.loads(line) for line in out.splitlines() if line.strip()]


def test_simulated_reading_streams_the_words_as_json_lines() -> None:
    run = fingereye("follow", "--simulate", PAGE, "--max-lines", "2", "--json")
    assert run.code == 0, run.err
    events = _events(run.out)
    words = [e["text"] for e in events if e["event"] == "word"]
    assert words == LINE_1 + LINE_2
    kinds = [e["event"] for e in events]
    assert "line_end" in kinds and "next_line" in kinds
    assert kinds[-1] == "summary"
    summary = events[-1]
    assert summary["words"] == len(words)
    assert summary["frames"] > 100
    times = [e["t_s"] for e in events[:-1]]
    assert times == sorted(times)


def test_mode_says_what_would_be_presented() -> None:
    run = fingereye(
        "follow", "--simulate", PAGE, "--max-lines", "1", "--mode", "audio", "--dry-run"
    )
    assert run.code == 0, run.err
    presented = [line for line in run.out.splitlines() if line.startswith("would present")]
    assert presented[:2] == [
        "would present (audio): cue moved to another line",
        "would present (audio): word 'This' ⠠⠹ on line 1",  # its cells in context
    ]
    assert sum("word" in line for line in presented) == len(LINE_1)


def test_mode_with_json_keeps_stdout_json(tmp_path: Path) -> None:
    run = fingereye(
        "follow", "--simulate", PAGE, "--max-lines", "1", "--mode", "both", "--json", "--dry-run"
    )
    assert run.code == 0, run.err
    assert all(isinstance(e, dict) for e in _events(run.out))
    assert "would present (both): word 'This' ⠠⠹ on line 1" in run.err
    assert "would present (both): word '12' ⠼⠁⠃ on line 1" in run.err


def test_followed_words_reach_the_braille_output_and_speech() -> None:
    import time

    from app.commands.follow import present_events
    from app.presenter import PresenterSettings
    from app.presenter.follow import LivePresenter
    from drivers.braille_out.base import RecordingBraille
    from drivers.speech.base import RecordingSpeech
    from vision.follow import Follower, FollowSettings
    from vision.image_io import load_image
    from vision.page_model import build_page_model_isolated
    from vision.synth import SimulatedFingertip, TrajectorySettings

    model = build_page_model_isolated(PAGE)
    sim = SimulatedFingertip(load_image(PAGE), model, TrajectorySettings(max_lines=1))
    braille, speech = RecordingBraille(), RecordingSpeech()
    live = LivePresenter(braille, speech, PresenterSettings(mode="both", reading_speed_wpm=120))
    follower = Follower(model, FollowSettings())
    try:
        for frame in sim:
            present_events(follower.process(frame.image, frame.t_s, frame.index), live)
            time.sleep(0.002)  # the presenter runs on its own thread, as with a live camera
        time.sleep(1.0)
    finally:
        live.presenter.close()
    spoken = speech.texts
    # the finger moves faster than speech, so later words may cut earlier ones short, but every
    # word the finger entered was started, in reading order
    assert [t for t in spoken if t in LINE_1][:3] == LINE_1[:3]
    assert set(LINE_1) <= set(spoken)
    shown = [s.text for s in braille.shown if s.cells]
    assert shown and shown[0] == "This"


def test_a_recorded_video_is_followed_on_the_page_given(tmp_path: Path) -> None:
    from vision.image_io import load_image
    from vision.page_model import build_page_model_isolated
    from vision.synth import SimulatedFingertip, TrajectorySettings

    model = build_page_model_isolated(PAGE)
    sim = SimulatedFingertip(load_image(PAGE), model, TrajectorySettings(max_lines=1))
    video = tmp_path / "finger.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 30, (320, 240))
    for frame in sim:
        writer.write(frame.image)
    writer.release()
    run = fingereye("follow", "--video", str(video), "--page", PAGE, "--json")
    assert run.code == 0, run.err
    words = [e["text"] for e in _events(run.out) if e["event"] == "word"]
    assert words == LINE_1


def test_bad_input_gets_one_line_and_the_right_exit_code(tmp_path: Path) -> None:
    missing = fingereye("follow", "--simulate", str(tmp_path / "none.png"))
    assert missing.code == 5 and missing.err.strip().count("\n") == 0
    assert "no such file" in missing.err and "Traceback" not in missing.err
    notimage = tmp_path / "page.png"
    notimage.write_text("hello")
    bad = fingereye("follow", "--simulate", str(notimage))
    assert bad.code == 5 and "Traceback" not in bad.err
    camera = fingereye("follow", "--camera", "97")
    assert camera.code == 4 and "no camera" in camera.err
    size = fingereye("follow", "--simulate", PAGE, "--frame-size", "big")
    assert size.code == 5 and "WIDTHxHEIGHT" in size.err
    nosource = fingereye("follow")
    assert nosource.code == 2


def test_bench_follow_reports_the_figures() -> None:
    run = fingereye(
        "bench", "follow", "--page", PAGE, "--max-lines", "2", "--baseline-frames", "3", "--json"
    )
    assert run.code == 0, run.err
    doc = run.json()
    for key in ("hit_rate", "false_word_rate"):
        assert 0.0 <= doc[key] <= 1.0
    assert doc["hit_rate"] >= 0.9
    for key in ("median_ms", "p95_ms", "localisation_error_px", "latency_ms", "peak_rss_mb"):
        assert doc[key] > 0
    assert doc["baseline_median_ms"] > doc["median_ms"]
    assert doc["speedup"] > 1
    assert doc["words_truth"] == len(LINE_1 + LINE_2)
    bad = fingereye("bench", "follow", "--page", PAGE, "--wpm", "5")
    assert bad.code == 5


def test_a_folder_of_frames_is_followed(tmp_path: Path) -> None:
    from vision.image_io import load_image
    from vision.page_model import build_page_model_isolated
    from vision.synth import SimulatedFingertip, TrajectorySettings

    model = build_page_model_isolated(PAGE)
    sim = SimulatedFingertip(load_image(PAGE), model, TrajectorySettings(max_lines=1))
    for frame in sim:
        cv2.imwrite(str(tmp_path / f"frame{frame.index:05d}.png"), frame.image)
    run = fingereye("follow", "--folder", str(tmp_path), "--page", PAGE)
    assert run.code == 0, run.err
    assert "  This  (line 1)" in run.out
    assert run.out.strip().splitlines()[-1].startswith(f"{len(LINE_1)} words from")


def test_guidance_cues_are_heard_as_earcons() -> None:
    from app.presenter import PresenterSettings
    from app.presenter.follow import LivePresenter
    from drivers.braille_out.base import RecordingBraille
    from drivers.speech.base import RecordingSpeech
    from drivers.speech.earcons import earcon

    speech = RecordingSpeech()
    live = LivePresenter(RecordingBraille(), speech, PresenterSettings(mode="audio"))
    try:
        for cue in ("drift_above", "drift_below", "recovered", "line_end", "line_jump"):
            live.present_cue(cue, 0)
    finally:
        live.presenter.close()
    heard = [name for _t, name in speech.earcons]
    assert heard == ["drift_above", "drift_below", "tracking_recovered", "line_end"]
    # above and below are told apart by pitch, not only by name
    above, below = earcon("drift_above"), earcon("drift_below")
    import numpy as np

    def zero_crossings(clip) -> int:  # type: ignore[no-untyped-def]
        s = clip.samples.astype(float)
        return int(np.sum(np.abs(np.diff(np.sign(s))) > 0))

    assert zero_crossings(above) > 2 * zero_crossings(below)
