"""The page being followed: its model, its braille in context, and the frames over it.

The page model's lines are translated once, each line in context (capital and number signs,
contractions that span words), and a followed word's cells are looked up by its ``word_id``.
The frames come from the simulated fingertip camera over the page image (reading like a finger
at the profile's speed), a live camera, a recorded video or a folder of frames.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from app.braille import BrailleTranslator
from drivers.camera import CameraSource, ImageFolderSource, VideoFileSource, open_live_camera
from drivers.camera.simulated import SimulatedCamera
from drivers.cells import Cell
from drivers.errors import DriverError
from vision.errors import VisionError
from vision.image_io import load_image
from vision.page_model import PageModel, PageModelError, build_page_model_isolated
from vision.quality import QualityGate

FIRST_FRAMES = 30  # frames looked at for a whole-page shot when no page image is given


class PageUnreadable(Exception):
    """No page to follow: one sentence for the reader says why."""


@dataclass(frozen=True)
class PageBraille:
    """Each word of a page model with the cells it has in its line."""

    cells_by_word: tuple[tuple[Cell, ...], ...]  # indexed by word_id

    @classmethod
    def from_model(cls, model: PageModel, translator: BrailleTranslator) -> PageBraille:
        cells: list[tuple[Cell, ...]] = [()] * len(model.words)
        for line in model.lines:
            texts = [model.words[w].text for w in line.word_ids]
            for wid, word_cells in zip(
                line.word_ids, translator.translate_line_words(texts), strict=True
            ):
                cells[wid] = word_cells
        return cls(tuple(cells))

    def cells(self, word_id: int) -> tuple[Cell, ...]:
        return self.cells_by_word[word_id]


@dataclass(frozen=True)
class FrameSources:
    """Where the frames come from: the simulated finger (all None) or one real source."""

    page: Path | None = None  # the page image (the simulator's page; or the whole-page shot)
    camera: int | None = None
    video: Path | None = None
    folder: Path | None = None
    frame_size: tuple[int, int] = (320, 240)
    max_lines: int = 0  # the simulated finger reads only the first N lines (0: all)

    @property
    def simulated(self) -> bool:
        return self.camera is None and self.video is None and self.folder is None

    @property
    def description(self) -> str:
        if self.camera is not None:
            return f"camera {self.camera}"
        if self.video is not None:
            return str(self.video)
        if self.folder is not None:
            return str(self.folder)
        return f"simulated finger over {self.page or 'the sample page'}"


@dataclass
class FollowPage:
    """An open frame source over a page the follower can locate."""

    model: PageModel
    source: CameraSource
    braille: PageBraille
    paced: bool  # frames carry media time: the engine plays them at that pace
    restartable: bool  # the source can be read again from its start (simulator, video, folder)


def sample_page_path() -> Path:
    from app.demo import sample_page_path as sample

    return sample()


def build_model(path: Path, engine: str | None = None, lang: str = "eng") -> PageModel:
    """The page model of an image (OCR in a child process, ``engine`` by name), or
    ``PageUnreadable``."""
    try:
        load_image(path)  # a clear message for a bad image before the child reads it
        return build_page_model_isolated(path, engine, lang=lang)
    except PageModelError as exc:
        raise PageUnreadable(f"this page has no print I can follow ({exc})") from exc
    except VisionError as exc:
        raise PageUnreadable(f"the page image cannot be read: {exc}") from exc


def open_page(
    sources: FrameSources,
    translator: BrailleTranslator,
    reading_speed_wpm: float,
    engine: str | None = None,
    lang: str = "eng",
) -> FollowPage:
    """Open the frame source and read its page once. Blocks (OCR): call it in a worker.

    Raises ``PageUnreadable`` with one sentence for the reader.
    """
    if sources.simulated:
        from vision.synth.camera import SimulatedFingertip
        from vision.synth.render import RenderSettings
        from vision.synth.trajectory import TrajectorySettings

        path = sources.page or sample_page_path()
        model = build_model(path, engine, lang)
        fingertip = SimulatedFingertip(
            load_image(path),
            model,
            TrajectorySettings(
                reading_speed_wpm=max(20.0, float(reading_speed_wpm)), max_lines=sources.max_lines
            ),
            RenderSettings(frame_size=sources.frame_size),
        )
        sim = SimulatedCamera(fingertip)
        sim.open()
        return FollowPage(model, sim, PageBraille.from_model(model, translator), True, True)
    source: CameraSource
    if sources.video is not None:
        source = VideoFileSource(sources.video)
    elif sources.folder is not None:
        source = ImageFolderSource(sources.folder)
    else:
        assert sources.camera is not None
        source = open_live_camera(sources.camera)
    try:
        source.open()
        model = (
            build_model(sources.page, engine, lang)
            if sources.page
            else model_from_first_frame(source, engine, lang)
        )
    except DriverError as exc:  # not there, or opens and gives nothing in time
        source.close()
        raise PageUnreadable(f"{sources.description} gives no pictures: {exc}") from exc
    except BaseException:
        source.close()
        raise
    live = sources.camera is not None
    return FollowPage(model, source, PageBraille.from_model(model, translator), not live, not live)


def model_from_first_frame(
    source: CameraSource, engine: str | None = None, lang: str = "eng"
) -> PageModel:
    """The research's way: the camera first sees the whole page from a distance."""
    gate = QualityGate()
    for _ in range(FIRST_FRAMES):
        frame = source.read()
        if frame is None:
            break
        if gate.judge(frame.image).ok:
            with tempfile.TemporaryDirectory() as tmp:
                path = Path(tmp) / "page.png"
                cv2.imwrite(str(path), np.ascontiguousarray(frame.image))
                return build_model(path, engine, lang)
    raise PageUnreadable("no usable picture of the whole page at the start; give it with --page")
