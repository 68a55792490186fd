"""The PtzCamera base: aim (absolute pan, tilt, direct zoom), ask where it is, take a frame."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from drivers.errors import DriverError


class PtzError(DriverError):
    """A PTZ request the camera cannot carry out (outside its range, no frame source)."""


@dataclass(frozen=True)
class PtzPosition:
    pan_deg: float
    tilt_deg: float
    zoom: float  # optical magnification, 1 = widest

    def as_json(self) -> dict[str, float]:
        return {
            "pan_deg": round(self.pan_deg, 3),
            "tilt_deg": round(self.tilt_deg, 3),
            "zoom": round(self.zoom, 3),
        }


@dataclass(frozen=True)
class PtzLimits:
    """The mechanical range; the EVI-D100's by default."""

    pan_deg: tuple[float, float] = (-100.0, 100.0)
    tilt_deg: tuple[float, float] = (-25.0, 25.0)
    zoom: tuple[float, float] = (1.0, 10.0)

    def check(self, pan_deg: float, tilt_deg: float, zoom: float) -> None:
        for name, value, (lo, hi) in (
            ("pan", pan_deg, self.pan_deg),
            ("tilt", tilt_deg, self.tilt_deg),
            ("zoom", zoom, self.zoom),
        ):
            if not lo - 1e-9 <= value <= hi + 1e-9:
                raise PtzError(f"{name} {value:.2f} is outside the camera's range {lo}..{hi}")


class PtzCamera(ABC):
    """One pan-tilt-zoom camera. ``check()`` has no side effects; ``close()`` always works."""

    name: str = "ptz"
    limits: PtzLimits = PtzLimits()

    @classmethod
    def check(cls) -> bool:
        """Whether this kind of camera can be used here (library present)."""
        return True

    @abstractmethod
    def move_to(self, pan_deg: float, tilt_deg: float, zoom: float) -> PtzPosition:
        """Absolute pan-tilt and direct zoom; returns once the camera is there."""

    @abstractmethod
    def position(self) -> PtzPosition:
        """Where the camera says it is now."""

    @abstractmethod
    def capture(self) -> np.ndarray:
        """One BGR frame at the current position."""

    def capture_at(self, pan_deg: float, tilt_deg: float, zoom: float) -> np.ndarray:
        """Aim, wait until there, take a frame (what the calibration and run time call)."""
        self.move_to(pan_deg, tilt_deg, zoom)
        return self.capture()

    def close(self) -> None:  # noqa: B027 - cameras without resources need nothing
        """Release the port or device."""

    def __enter__(self) -> PtzCamera:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
