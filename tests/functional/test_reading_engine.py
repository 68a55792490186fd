"""The reading engine as users run it: the simulated finger over a real page, through the
follower and the presenter, to recording outputs. Judged by what the reader would perceive: the
words spoken, the cells shown, the states said, the rows logged."""

from __future__ import annotations

import collections
import contextlib
import sqlite3
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

from app.braille import BrailleTranslator
from app.reading.backend import EventKind, ReadingEvent, ReadingMode, Tracking
from app.reading.engine import READ_TO_ME, Reading, ReadingSources, open_reading
from app.reading.live_session import SessionConfig
from app.reading.outputs import Outputs
from app.reading.page import FrameSources
from app.reading.profiles import TuiProfile
from drivers.braille_out.base import RecordingBraille
from drivers.speech.base import RecordingSpeech
from tests.conftest import SCANS

PAGE = SCANS / "phototest.tif"


@dataclass
class Run:
    reading: Reading
    braille: RecordingBraille
    speech: RecordingSpeech
    events: list[ReadingEvent] = field(default_factory=list)
    stop: threading.Event = field(default_factory=threading.Event)
    thread: threading.Thread | None = None

    @property
    def backend(self):  # type: ignore[no-untyped-def]
        return self.reading.backend

    def until(self, predicate: Callable[[], bool], timeout_s: float = 60.0) -> None:
        deadline = time.monotonic() + timeout_s
        while not predicate():
            assert time.monotonic() < deadline, "condition not reached in time"
            time.sleep(0.02)

    def kinds(self, kind: EventKind) -> list[ReadingEvent]:
        return [e for e in self.events if e.kind is kind]


def start(
    frames: FrameSources,
    mode: ReadingMode = ReadingMode.BOTH,
    wpm: int = 200,
    session: SessionConfig | None = None,
    reading: str = "follow",
) -> Run:
    braille, speech = RecordingBraille(cells_at_once=1), RecordingSpeech()
    profile = TuiProfile("reader", output_mode=mode, reading_speed_wpm=wpm)
    opened = open_reading(
        profile,
        ReadingSources(frames, reading=reading, close_view_ocr=False),
        outputs=Outputs(braille, speech),
        session=session,
    )
    run = Run(opened, braille, speech)
    opened.backend.subscribe(run.events.append)
    run.thread = threading.Thread(target=opened.backend.run, args=(run.stop,), daemon=True)
    run.thread.start()
    opened.backend.load()
    return run


@pytest.fixture
def close_runs() -> Iterator[list[Run]]:
    runs: list[Run] = []
    yield runs
    for run in runs:
        run.stop.set()
        if run.thread is not None:
            run.thread.join(10)
        run.reading.close()


def test_the_finger_reads_the_first_lines_to_braille_and_speech(
    close_runs: list[Run], fe_home: Path
) -> None:
    db = fe_home / "engine.sqlite3"
    run = start(FrameSources(page=PAGE, max_lines=2), session=SessionConfig(db, page="phototest"))
    close_runs.append(run)
    assert run.backend.state().word_count >= 50
    run.backend.start()
    run.until(lambda: run.backend.state().tracking is Tracking.END)
    said = run.speech.texts
    first_line = ["This", "is", "a", "lot", "of", "12", "point", "text", "to", "test", "the"]
    assert said[: len(first_line)] == first_line, said
    # Braille in context: "This" starts with the capital sign, "12" with the number sign,
    # exactly as the whole line translates (looked up by word_id, not translated alone).
    line = BrailleTranslator().translate_line_words(first_line)
    shown = [s for s in run.braille.shown if s.cells]
    firsts = {}
    for s in shown:
        firsts.setdefault(s.text, s.cells)
    assert firsts["This"] == (line[0][0],) and line[0][0] == 0x20
    assert firsts["12"] == (line[5][0],) and line[5][0] == 0x3C
    # The screen's state followed the finger: words with their line, then the end.
    words = run.kinds(EventKind.WORD)
    assert [e.state.word for e in words][:3] == ["This", "is", "a"]
    assert {e.state.line for e in words} == {0, 1}
    assert run.backend.state().tracking is Tracking.END
    # The words read landed in the session log, in order.
    run.stop.set()
    assert run.thread is not None
    run.thread.join(10)
    logged = [r[0] for r in sqlite3.connect(db).execute("SELECT word FROM words ORDER BY rowid")]
    assert logged[: len(first_line)] == first_line


def test_pausing_stops_the_finger_and_start_goes_on(close_runs: list[Run]) -> None:
    run = start(FrameSources(page=PAGE, max_lines=1), mode=ReadingMode.AUDIO)
    close_runs.append(run)
    run.backend.start()
    run.until(lambda: len(run.speech.texts) >= 2)
    run.backend.pause()
    time.sleep(0.3)
    n = len(run.speech.texts)
    time.sleep(1.0)
    assert len(run.speech.texts) == n  # nothing presented while paused
    run.backend.start()
    run.until(lambda: len(run.speech.texts) > n)
    # The keys step through the page's words as well: N gives the word after the current one.
    run.backend.pause()
    time.sleep(0.3)
    st = run.backend.state()
    n = len(run.speech.texts)
    run.backend.next()
    run.until(lambda: len(run.speech.texts) > n)
    assert run.speech.texts[n] == run.backend.state().word
    assert run.backend.state().word_index == st.word_index + 1


def test_read_to_me_paces_the_same_page_without_a_finger(close_runs: list[Run]) -> None:
    run = start(FrameSources(page=PAGE), mode=ReadingMode.AUDIO, wpm=400, reading=READ_TO_ME)
    close_runs.append(run)
    run.backend.start()
    run.until(lambda: len(run.speech.texts) >= 6)
    assert run.speech.texts[:6] == ["This", "is", "a", "lot", "of", "12"]


def _blank_page(tmp_path: Path) -> Path:
    path = tmp_path / "blank.png"
    cv2.imwrite(str(path), np.full((480, 640, 3), 235, np.uint8))
    return path


def _wall_photo(tmp_path: Path) -> Path:
    rng = np.random.default_rng(3)
    noise = cv2.GaussianBlur(rng.integers(80, 160, (480, 640), dtype=np.uint8), (0, 0), 9)
    path = tmp_path / "wall.png"
    cv2.imwrite(str(path), noise)
    return path


@pytest.mark.parametrize("page", [_blank_page, _wall_photo])
def test_a_page_with_no_print_is_one_sentence_and_nothing_read(
    page: Callable[[Path], Path], close_runs: list[Run], tmp_path: Path, fe_home: Path
) -> None:
    db = fe_home / "bad.sqlite3"
    run = start(FrameSources(page=page(tmp_path)), session=SessionConfig(db))
    close_runs.append(run)
    errors = run.kinds(EventKind.ERROR)
    assert len(errors) == 1 and "no print" in errors[0].detail
    assert run.backend.state().tracking is Tracking.FAILED
    run.backend.start()  # the app stays usable: start is answered, nothing is presented
    time.sleep(0.5)
    assert not [s for s in run.braille.shown if s.cells]
    assert not run.speech.texts
    run.stop.set()
    assert run.thread is not None
    run.thread.join(10)
    if db.exists():
        assert not list(sqlite3.connect(db).execute("SELECT word FROM words"))


def test_a_folder_of_non_images_is_one_sentence(close_runs: list[Run], tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("not a picture")
    (tmp_path / "broken.png").write_bytes(b"not a png at all")
    run = start(FrameSources(folder=tmp_path))
    close_runs.append(run)
    errors = run.kinds(EventKind.ERROR)
    assert len(errors) == 1, errors
    assert run.backend.state().tracking is Tracking.FAILED
    assert not [s for s in run.braille.shown if s.cells]


def _video_of_the_finger(tmp_path: Path, seconds: float) -> Path:
    from vision.image_io import load_image
    from vision.page_model import build_page_model_isolated
    from vision.synth.camera import SimulatedFingertip
    from vision.synth.trajectory import TrajectorySettings

    model = build_page_model_isolated(PAGE)
    sim = SimulatedFingertip(load_image(PAGE), model, TrajectorySettings(reading_speed_wpm=200))
    path = tmp_path / "finger.avi"
    out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (320, 240))
    for i in range(int(seconds * 30)):
        out.write(sim.frame(i).image)
    out.release()
    return path


def test_a_video_that_ends_says_so_and_can_be_read_again(
    close_runs: list[Run], tmp_path: Path
) -> None:
    video = _video_of_the_finger(tmp_path, 2.5)
    run = start(FrameSources(page=PAGE, video=video), mode=ReadingMode.AUDIO)
    close_runs.append(run)
    run.backend.start()
    run.until(lambda: run.backend.state().tracking is Tracking.END, 30)
    first = list(run.speech.texts)
    assert first[:2] == ["This", "is"], first
    run.backend.start()  # from the start again
    run.until(lambda: len(run.speech.texts) > len(first), 30)
    assert run.speech.texts[len(first)] == "This"


@dataclass
class CameraRun:
    backend: Any
    braille: RecordingBraille
    speech: RecordingSpeech
    events: list[ReadingEvent]

    def kinds(self, kind: EventKind) -> list[ReadingEvent]:
        return [e for e in self.events if e.kind is kind]


@contextlib.contextmanager
def _follow_camera(camera: object, wanted: Tracking, paced: bool) -> Iterator[CameraRun]:
    """The real follow backend on the sample page's model with ``camera`` as the fingertip
    camera, started and run until its tracking state is ``wanted``."""
    from app.reading.follow_backend import FollowReadingBackend
    from app.reading.page import FollowPage, PageBraille
    from vision.page_model import build_page_model_isolated

    model = build_page_model_isolated(PAGE)
    page = FollowPage(
        model,
        camera,  # type: ignore[arg-type]
        PageBraille.from_model(model, BrailleTranslator()),
        paced,
        False,
    )
    braille, speech = RecordingBraille(cells_at_once=1), RecordingSpeech()
    backend = FollowReadingBackend(lambda: page, braille, speech)
    run = CameraRun(backend, braille, speech, [])
    backend.subscribe(run.events.append)
    stop = threading.Event()
    thread = threading.Thread(target=backend.run, args=(stop,), daemon=True)
    thread.start()
    try:
        backend.load()
        backend.start()
        deadline = time.monotonic() + 10
        while backend.state().tracking is not wanted:
            assert time.monotonic() < deadline, f"never {wanted}"
            time.sleep(0.02)
        yield run
    finally:
        stop.set()
        thread.join(10)
        backend.close()


def test_a_finger_off_the_page_is_said_once_with_the_reason() -> None:
    from drivers.camera.base import CameraSource, Frame

    class DarkCamera(CameraSource):
        """A camera in a pocket: frames, all black."""

        def __init__(self) -> None:
            self.i = 0

        @classmethod
        def check(cls) -> bool:
            return True

        def open(self) -> None:
            pass

        def read(self, timeout_s: float = 2.0) -> Frame | None:
            self.i += 1
            return Frame(np.zeros((240, 320, 3), np.uint8), self.i / 30, self.i)

    with _follow_camera(DarkCamera(), Tracking.CAMERA_DARK, paced=True) as run:
        time.sleep(1.0)
        said = run.kinds(EventKind.TRACKING)
        assert [e.state.tracking for e in said] == [Tracking.CAMERA_DARK]  # once
        assert not [s for s in run.braille.shown if s.cells]


def test_a_camera_that_gives_no_frames_is_one_sentence() -> None:
    from drivers.camera.base import CameraSource, CameraTimeout, Frame

    class SilentCamera(CameraSource):
        @classmethod
        def check(cls) -> bool:
            return True

        def open(self) -> None:
            pass

        def read(self, timeout_s: float = 2.0) -> Frame | None:
            time.sleep(0.05)
            raise CameraTimeout(f"no frame from the camera within {timeout_s:.1f} s")

    with _follow_camera(SilentCamera(), Tracking.NO_CAMERA, paced=False) as run:
        time.sleep(0.5)
        errors = run.kinds(EventKind.ERROR)
        assert len(errors) == 1 and "gives no pictures" in errors[0].detail
        backend = run.backend
        assert not backend.state().playing
        assert not [s for s in run.braille.shown if s.cells] and not run.speech.texts
        backend.set_intensity(1.0)  # still usable
        assert backend.state().intensity_ma == 1.0


def test_drifting_is_said_at_most_once_in_ten_seconds_but_always_shown() -> None:
    """A finger wobbles about its line all the time: the reader hears "drifting" once in 10 s
    (a TRACKING event, which the front ends speak), while each change still reaches the screen
    (a STATUS event)."""
    from app.reading.follow_backend import DRIFT_SPOKEN_EVERY_S, FollowReadingBackend
    from vision.follow import FollowEvent, FollowKind

    backend = FollowReadingBackend(lambda: None, RecordingBraille(), RecordingSpeech())  # type: ignore[arg-type, return-value]
    events: list[ReadingEvent] = []
    backend.subscribe(events.append)
    try:
        wobble = [
            (0.0, FollowKind.DRIFT_ABOVE),
            (0.5, FollowKind.ON_LINE),
            (2.0, FollowKind.DRIFT_BELOW),
            (3.0, FollowKind.ON_LINE),
            (9.5, FollowKind.DRIFT_ABOVE),
            (9.9, FollowKind.ON_LINE),
            (10.5, FollowKind.DRIFT_BELOW),  # 10.5 s after the first said: said again
            (11.0, FollowKind.ON_LINE),
            (12.0, FollowKind.DRIFT_ABOVE),
        ]
        t0 = 1000.0
        for i, (t, kind) in enumerate(wobble):
            backend._on_follow(FollowEvent(kind, i, t), t0 + t, collections.Counter())
        said = [e.state.tracking for e in events if e.kind is EventKind.TRACKING]
        shown = [
            e.state.tracking
            for e in events
            if e.kind in (EventKind.TRACKING, EventKind.STATUS)
            and e.state.tracking in (Tracking.DRIFT_ABOVE, Tracking.DRIFT_BELOW)
        ]
        assert DRIFT_SPOKEN_EVERY_S == 10.0
        assert said == [Tracking.DRIFT_ABOVE, Tracking.DRIFT_BELOW]
        assert len(shown) == 5  # every drift reached the screen
    finally:
        backend.close()
