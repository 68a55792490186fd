"""The glove service's wire protocol (version 1): one JSON object per line over a Unix socket.

A client sends ``{"id": N, "op": NAME, "args": {...}}`` and gets ``{"id": N, "ok": true,
"result": ..., "state": {...}}`` or ``{"id": N, "ok": false, "error": {"type": T, "message":
M}}``. The service also sends ``{"event": {...}}`` lines at any time (the driver's events, the
prolonged-use warnings). The first request must be ``hello`` with ``"version": VERSION``; a
service speaking another version answers with ``VersionMismatch`` and closes.
"""

from __future__ import annotations

import dataclasses
import json
import socket
from typing import Any

from drivers.glove import events as ge
from drivers.glove.settings import StimulationSettings

VERSION = 1
MAX_LINE_BYTES = 1 << 20

# Errors carried by name; the client raises the matching class (anything else: GloveError).
ERROR_TYPES = (
    "StimulationStopped",
    "SettingsError",
    "GloveNotFound",
    "GloveFault",
    "ValueError",
    "UnknownUser",
    "GloveBusy",
    "VersionMismatch",
    "BadRequest",
)

_EVENT_TYPES: dict[str, type] = {
    cls.__name__: cls
    for cls in (
        ge.CellPresented,
        ge.IntensityChanged,
        ge.FaultEvent,
        ge.EmergencyStop,
        ge.Rearmed,
        ge.TelemetrySecond,
        ge.UsageWarning,
        ge.UsageLimitReached,
    )
}


def encode(message: dict[str, Any]) -> bytes:
    return (json.dumps(message, separators=(",", ":")) + "\n").encode("utf-8")


class LineReader:
    """Whole lines from a stream socket (``None`` when the peer closed it)."""

    def __init__(self, sock: socket.socket) -> None:
        self._sock = sock
        self._buf = b""

    def read(self) -> dict[str, Any] | None:
        while b"\n" not in self._buf:
            if len(self._buf) > MAX_LINE_BYTES:
                raise ValueError("protocol line too long")
            try:
                chunk = self._sock.recv(65536)
            except OSError:
                return None
            if not chunk:
                return None
            self._buf += chunk
        line, self._buf = self._buf.split(b"\n", 1)
        message = json.loads(line)
        if not isinstance(message, dict):
            raise ValueError("a protocol message is a JSON object")
        return message


def event_to_json(event: object) -> dict[str, Any]:
    """A driver event as JSON (its class name in ``type``)."""
    if not dataclasses.is_dataclass(event) or isinstance(event, type):
        raise TypeError(f"not an event: {event!r}")
    doc = dataclasses.asdict(event)
    doc["type"] = type(event).__name__
    return doc


def event_from_json(doc: dict[str, Any]) -> object:
    """The event object again (unknown types: ``ValueError``)."""
    kind = doc.get("type")
    cls = _EVENT_TYPES.get(str(kind))
    if cls is None:
        raise ValueError(f"unknown event type {kind!r}")
    fields = {k: v for k, v in doc.items() if k != "type"}
    if cls is ge.FaultEvent:
        fields["kind"] = ge.FaultKind(fields["kind"])
    if cls is ge.TelemetrySecond:
        fields["electrodes"] = tuple(ge.ElectrodeSecond(**e) for e in fields["electrodes"])
    return cls(**fields)


def settings_to_json(settings: StimulationSettings) -> dict[str, Any]:
    doc = dataclasses.asdict(settings)
    if settings.electrode_gains is not None:
        doc["electrode_gains"] = list(settings.electrode_gains)
    return doc


def settings_from_json(doc: dict[str, Any]) -> StimulationSettings:
    """Settings from JSON; unknown fields are refused (``SettingsError`` for bad values)."""
    known = {f.name for f in dataclasses.fields(StimulationSettings)}
    unknown = sorted(set(doc) - known)
    if unknown:
        raise ValueError(f"unknown stimulation setting {unknown[0]!r}")
    fields = dict(doc)
    if fields.get("electrode_gains") is not None:
        fields["electrode_gains"] = tuple(fields["electrode_gains"])
    return StimulationSettings(**fields)


class VersionError(ValueError):
    """The peer speaks another protocol version."""
