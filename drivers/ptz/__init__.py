"""PTZ cameras behind one interface: Sony VISCA over RS-232, the virtual camera, a simulator."""

from __future__ import annotations

from drivers.ptz.base import PtzCamera, PtzLimits, PtzPosition

__all__ = ["PtzCamera", "PtzLimits", "PtzPosition"]
