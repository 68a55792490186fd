"""The clinician's side: the crash-safe session log, prolonged-use limits, comfort calibration,
the braille-recognition test, access control, exports and reports (see docs/clinician.md)."""

from app.sessions.events import (
    AdverseEvent,
    ComfortRating,
    ElectrodeSummary,
    EmergencyStop,
    Fault,
    IntensityChanged,
    LimitNotice,
    LogDiskFull,
    LogEvent,
    LogRecordsDropped,
    LogRecovered,
    LogWriteFailed,
    ModeChanged,
    Pause,
    SessionEnd,
    SessionStart,
    WordPresented,
)
from app.sessions.schema import open_database
from app.sessions.store import SessionStore, Viewer
from app.sessions.writer import SessionHandle, SessionLog

__all__ = [
    "AdverseEvent",
    "ComfortRating",
    "ElectrodeSummary",
    "EmergencyStop",
    "Fault",
    "IntensityChanged",
    "LimitNotice",
    "LogDiskFull",
    "LogEvent",
    "LogRecordsDropped",
    "LogRecovered",
    "LogWriteFailed",
    "ModeChanged",
    "Pause",
    "SessionEnd",
    "SessionHandle",
    "SessionLog",
    "SessionStart",
    "SessionStore",
    "Viewer",
    "WordPresented",
    "open_database",
]
