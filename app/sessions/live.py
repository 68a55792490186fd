"""Feeding a live reading into the session log: the glove driver's and the presenter's events
mapped to the log's own record types (see docs/clinician.md for the mapping)."""

from __future__ import annotations

from collections.abc import Callable

from app.presenter import events as pe
from app.sessions import events as ev
from app.sessions.writer import SessionHandle
from drivers.glove import events as ge
from drivers.speech.base import SpeechOutput


def glove_listener(session: SessionHandle) -> Callable[[object], None]:
    """A glove-driver listener that records faults, stops, intensity and per-second telemetry."""

    def listen(event: object) -> None:
        if session.ended:
            return
        if isinstance(event, ge.TelemetrySecond):
            for e in event.electrodes:
                if e.impedance_kohm is None:
                    continue  # no pulse was sensed on it that second: nothing to summarise
                session.record(
                    ev.ElectrodeSummary(
                        e.electrode,
                        e.mean_current_ma,
                        e.max_current_ma,
                        e.max_voltage_v,
                        e.impedance_kohm,
                    )
                )
        elif isinstance(event, ge.FaultEvent):
            session.record(ev.Fault(str(event.kind), event.detail, event.electrode))
        elif isinstance(event, ge.EmergencyStop):
            session.record(ev.EmergencyStop(event.source))
        elif isinstance(event, ge.IntensityChanged):
            session.record(ev.IntensityChanged(event.target_ma))
        elif isinstance(event, ge.UsageWarning):
            session.record(ev.LimitNotice(event.limit, event.left_s))
        elif isinstance(event, ge.UsageLimitReached):
            session.record(ev.LimitNotice(event.limit, 0.0, reached=True))

    return listen


def usage_speaker(
    speech: SpeechOutput, on_limit: Callable[[], None] = lambda: None
) -> Callable[[object], None]:
    """A glove listener that speaks the glove service's prolonged-use warnings and, at the
    limit, says so and calls ``on_limit`` (the service has ramped the glove down already)."""
    from app.sessions.limits import limit_reached_phrase, warning_phrase

    def listen(event: object) -> None:
        if isinstance(event, ge.UsageWarning):
            speech.speak(warning_phrase(event.limit, event.left_s))
        elif isinstance(event, ge.UsageLimitReached):
            speech.speak(limit_reached_phrase(event.limit))
            on_limit()

    return listen


def presenter_listener(session: SessionHandle) -> Callable[[pe.PresenterEvent], None]:
    """A presenter listener that records words presented, pauses and mode changes."""

    def listen(event: pe.PresenterEvent) -> None:
        if session.ended:
            return
        if isinstance(event, pe.WordPresented):
            session.record(ev.WordPresented(event.text, tuple(event.cells)))
        elif isinstance(event, pe.Paused):
            session.record(ev.Pause(event.paused))
        elif isinstance(event, pe.ModeChanged):
            session.record(ev.ModeChanged(event.mode))

    return listen
