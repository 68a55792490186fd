"""Camera sources: recorded files and folders, live-camera probing, the capture thread, and the
simulated fingertip camera, all behind the one interface."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
import pytest

from drivers.camera import (
    CameraError,
    CameraTimeout,
    ImageFolderSource,
    OpenCVCamera,
    Picamera2Camera,
    VideoFileSource,
    open_live_camera,
)
from drivers.camera.base import CaptureThread, LiveCamera
from drivers.camera.simulated import SimulatedCamera
from drivers.errors import DeviceNotFound, MissingDriverDependency
from tests.conftest import SCANS
from vision.image_io import load_image


def _numbered(i: int) -> np.ndarray:
    image = np.zeros((48, 64, 3), np.uint8)
    image[:, :, 1] = 40 * i  # each frame tells its number
    return image


def test_folder_frames_come_in_name_order_and_broken_files_are_skipped(tmp_path: Path) -> None:
    for i in (3, 1, 2):
        cv2.imwrite(str(tmp_path / f"f{i:03d}.png"), _numbered(i))
    (tmp_path / "f002b.png").write_bytes(b"broken")
    (tmp_path / "notes.txt").write_text("not a frame")
    with ImageFolderSource(tmp_path, fps=10) as source:
        frames = list(source.frames())
    assert [int(f.image[0, 0, 1]) // 40 for f in frames] == [1, 2, 3]
    assert [round(f.t_s, 2) for f in frames] == [0.0, 0.1, 0.3]  # the broken one's slot is a gap
    assert [p.name for p in source.unreadable] == ["f002b.png"]  # type: ignore[attr-defined]


def test_folder_errors_are_clear(tmp_path: Path) -> None:
    with pytest.raises(CameraError, match="no such folder"):
        ImageFolderSource(tmp_path / "missing").open()
    with pytest.raises(CameraError, match="holds no images"):
        ImageFolderSource(tmp_path).open()


def test_a_video_file_plays_every_frame_with_media_time(tmp_path: Path) -> None:
    path = tmp_path / "finger.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 25, (64, 48))
    for i in range(6):
        writer.write(_numbered(i))
    writer.release()
    with VideoFileSource(path) as source:
        frames = list(source.frames())
    assert len(frames) == 6
    assert [f.index for f in frames] == list(range(6))
    assert frames[-1].t_s == pytest.approx(5 / 25)
    assert [round(f.image[:, :, 1].mean() / 40) for f in frames] == list(range(6))


def test_a_bad_video_file_says_so(tmp_path: Path) -> None:
    with pytest.raises(CameraError, match="no such video"):
        VideoFileSource(tmp_path / "nope.avi").open()
    junk = tmp_path / "junk.avi"
    junk.write_bytes(b"\x00" * 100)
    with pytest.raises(CameraError, match="not a video"):
        VideoFileSource(junk).open()


def test_live_camera_probes_have_no_side_effects_and_fail_clearly() -> None:
    assert OpenCVCamera.check() is True
    assert OpenCVCamera.device_exists(97) is False
    with pytest.raises(DeviceNotFound, match="no camera 97"):
        OpenCVCamera(97).open()
    if not Picamera2Camera.check():
        with pytest.raises(MissingDriverDependency, match="picamera2"):
            Picamera2Camera().open()
    with pytest.raises(DeviceNotFound):
        open_live_camera(97)


def test_the_capture_thread_keeps_only_the_newest_frame() -> None:
    count = 0

    def grab() -> np.ndarray:
        nonlocal count
        count += 1
        time.sleep(0.002)
        return _numbered(count % 6)

    thread = CaptureThread(grab, "test")
    thread.start()
    time.sleep(0.1)
    first = thread.read(1.0)
    assert first.index > 5  # older frames were dropped, not queued
    thread.stop()


def test_a_silent_or_failing_device_ends_in_an_error_not_a_hang() -> None:
    stop = threading.Event()

    def silent() -> np.ndarray | None:
        stop.wait(0.5)
        return None

    thread = CaptureThread(silent, "silent")
    thread.start()
    t0 = time.monotonic()
    with pytest.raises(CameraTimeout):
        thread.read(0.2)
    assert time.monotonic() - t0 < 1.0
    stop.set()
    thread.stop()

    def broken() -> np.ndarray:
        raise OSError("USB unplugged")

    thread = CaptureThread(broken, "broken")
    thread.start()
    with pytest.raises(CameraError, match="USB unplugged"):
        thread.read(1.0)
    thread.stop()


def test_the_simulated_camera_reads_a_real_page(tmp_path: Path) -> None:
    from vision.page_model import build_page_model_isolated
    from vision.synth import TrajectorySettings
    from vision.synth.camera import SimulatedFingertip

    page = load_image(SCANS / "phototest.tif")
    model = build_page_model_isolated(SCANS / "phototest.tif")
    fingertip = SimulatedFingertip(page, model, TrajectorySettings(max_lines=1))
    camera = SimulatedCamera(fingertip)
    assert SimulatedCamera.check()
    with camera:
        frames = list(camera.frames())
    assert len(frames) == fingertip.frame_count > 100
    assert frames[0].image.shape == (240, 320, 3)
    assert [model.words[w].text for w in fingertip.word_sequence][:3] == ["This", "is", "a"]
    assert camera.last is not None and camera.last.index == frames[-1].index
    assert frames[1].t_s - frames[0].t_s == pytest.approx(1 / 30)


class _CountingCamera(LiveCamera):
    """A live camera whose device is a counter: what the base class opens and frees."""

    def __init__(self) -> None:
        super().__init__()
        self.opened = self.released = 0

    @classmethod
    def check(cls) -> bool:
        return True

    def _start(self) -> tuple[Callable[[], np.ndarray | None], str]:
        self.opened += 1
        return (lambda: np.full((4, 4, 3), self.opened, np.uint8)), "counting"

    def _release(self) -> None:
        self.released += 1


def test_a_live_camera_opens_once_reads_on_demand_and_closes_safely_twice() -> None:
    cam = _CountingCamera()
    frame = cam.read(1.0)  # reading opens the device
    assert frame is not None and frame.image.shape == (4, 4, 3)
    cam.open()  # already open: the device is not opened again
    assert cam.opened == 1
    cam.close()
    assert cam.released == 1
    cam.close()  # a second close must not fail (the subclass frees only what it holds)
    with cam as same:  # and it can be opened again after a close
        assert same.read(1.0) is not None
    assert cam.opened == 2
