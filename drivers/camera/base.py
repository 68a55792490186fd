"""The camera source interface: frames with timestamps from any camera, file or simulator.

Every source has a side-effect-free ``check()`` (is the library there?), ``open()``/``close()``,
and ``read(timeout_s)`` that returns a frame, or None at the end of a file or folder; a device that
gives nothing within the timeout raises :class:`CameraTimeout` instead of hanging the reader.
Devices are read by a capture thread that keeps only the newest frame, so a slow consumer never
builds a backlog (the follower wants the finger's position now, not a second ago).
"""

from __future__ import annotations

import contextlib
import queue
import threading
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from types import TracebackType

import numpy as np

from drivers.errors import DriverError, HardwareFault


class CameraError(DriverError):
    """A camera source could not be opened or read."""


class CameraTimeout(HardwareFault):
    """The camera delivered no frame in time."""


@dataclass(frozen=True)
class Frame:
    image: np.ndarray  # 8-bit BGR (or grey), as the source delivers it
    t_s: float  # capture time: monotonic seconds for devices, media time for files
    index: int


class CameraSource(ABC):
    name = "camera"
    description = ""

    @classmethod
    @abstractmethod
    def check(cls) -> bool:
        """Whether this kind of source can work here (its library is installed). No side effects."""

    @abstractmethod
    def open(self) -> None:
        """Start delivering frames; raises CameraError (or DeviceNotFound) saying why not."""

    @abstractmethod
    def read(self, timeout_s: float = 2.0) -> Frame | None:
        """The next frame; None when a file or folder has no more."""

    def close(self) -> None:  # noqa: B027 - sources without resources need nothing
        """Stop and release the source. Safe to call twice."""

    def frames(self, timeout_s: float = 2.0) -> Iterator[Frame]:
        while True:
            frame = self.read(timeout_s)
            if frame is None:
                return
            yield frame

    def __enter__(self) -> CameraSource:
        self.open()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


class CaptureThread:
    """Reads a blocking device in its own thread; keeps only the newest frame."""

    def __init__(self, grab: Callable[[], np.ndarray | None], name: str) -> None:
        self._grab = grab
        self._latest: queue.Queue[Frame | BaseException] = queue.Queue(maxsize=1)
        self._stop = threading.Event()
        self._index = 0
        self._thread = threading.Thread(target=self._run, name=f"capture-{name}", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def _put(self, item: Frame | BaseException) -> None:
        with contextlib.suppress(queue.Empty):
            self._latest.get_nowait()  # drop the stale frame
        self._latest.put_nowait(item)

    def _run(self) -> None:
        failures = 0
        while not self._stop.is_set():
            try:
                image = self._grab()
            except Exception as exc:  # the device's own error ends up in read(), not lost
                self._put(CameraError(f"camera read failed: {exc}"))
                return
            if image is None:
                failures += 1
                if failures > 50:
                    self._put(CameraError("the camera stopped delivering frames"))
                    return
                time.sleep(0.01)
                continue
            failures = 0
            self._put(Frame(image, time.monotonic(), self._index))
            self._index += 1

    def read(self, timeout_s: float) -> Frame:
        try:
            item = self._latest.get(timeout=timeout_s)
        except queue.Empty as exc:
            raise CameraTimeout(f"no frame from the camera within {timeout_s:.1f} s") from exc
        if isinstance(item, BaseException):
            raise item
        return item

    def stop(self, timeout_s: float = 2.0) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout_s)


class LiveCamera(CameraSource):
    """A live camera: a capture thread keeps only the newest frame, ``read`` waits for it.

    Subclasses open their device in ``_start`` (returning the function that grabs one frame) and
    free it in ``_release``; opening twice, reading before opening and closing twice are handled
    here once.
    """

    def __init__(self) -> None:
        self._thread: CaptureThread | None = None

    @abstractmethod
    def _start(self) -> tuple[Callable[[], np.ndarray | None], str]:
        """Open the device; the frame grabber and the capture thread's name."""

    @abstractmethod
    def _release(self) -> None:
        """Free the device (after the capture thread has stopped)."""

    def open(self) -> None:
        if self._thread is not None:
            return  # already open
        grab, name = self._start()
        self._thread = CaptureThread(grab, name)
        self._thread.start()

    def read(self, timeout_s: float = 2.0) -> Frame | None:
        if self._thread is None:
            self.open()
        assert self._thread is not None
        return self._thread.read(timeout_s)

    def close(self) -> None:
        if self._thread is not None:
            self._thread.stop()
            self._thread = None
        self._release()
