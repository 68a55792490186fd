"""A TUI reading session in the session log, with its prolonged-use limits and comfort questions.

The same glue as ``fingereye demo --headless``: :func:`app.sessions.adapters.logged_session` with
:func:`app.sessions.live.glove_listener` on the glove driver and
:func:`app.sessions.live.presenter_listener` on the presenter. On top, the user's limits
(``fingereye sessions limits``, and the profile's maximum session minutes, whichever is shorter)
are watched by :class:`app.sessions.limits.UsageMonitor`: at a limit the current ramps down and
stimulation stops; and :class:`app.sessions.prompts.ComfortPrompter` asks for a comfort rating
every N minutes.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass

from app.presenter import Presenter
from app.reading.backend import ReadingSettings, ReadingState
from app.sessions import events as ev
from app.sessions.adapters import logged_session
from app.sessions.limits import UsageLimits, UsageMonitor, load_limits, ramp_down_and_stop
from app.sessions.live import glove_listener, presenter_listener
from app.sessions.prompts import QUESTION, QUESTION_KEYS, ComfortPrompter
from app.sessions.schema import open_database
from app.sessions.store import used_today_s
from app.sessions.writer import SessionHandle
from drivers.braille_out.glove import GloveHandle
from drivers.speech.base import SpeechOutput

log = logging.getLogger(__name__)

DEFAULT_COMFORT_INTERVAL_S = 600.0
LIMIT_RAMP_S = 2.0


@dataclass(frozen=True)
class SessionConfig:
    """Where and for whom reading sessions are logged."""

    db_path: str | os.PathLike[str]
    user: str | None = None  # None: the profile's name
    device_id: str | None = None
    comfort_interval_s: float | None = DEFAULT_COMFORT_INTERVAL_S  # None: never asked
    page: str = ""
    clock: Callable[[], float] = time.monotonic
    limit_ramp_s: float = LIMIT_RAMP_S
    voice_answers: bool = True  # False without a microphone: the question says "press" only


class _GloveStimulator:
    """The glove as :func:`ramp_down_and_stop` wants it; ``stop`` ends reading."""

    def __init__(self, driver: GloveHandle, stop: Callable[[], None]) -> None:
        self._driver = driver
        self._stop = stop

    def set_intensity_ma(self, intensity_ma: float, electrode: int | None = None) -> None:
        self._driver.set_intensity(intensity_ma, "limit")

    def present_cell(self, cell: int, duration_s: float) -> None:
        self._driver.present_cell(cell, duration_s)

    def stop(self) -> None:
        self._driver.set_intensity(0.0, "limit")
        self._stop()


def session_limits(
    stored: UsageLimits | None, max_session_minutes: int | None
) -> UsageLimits | None:
    """The clinician's stored limits, with the profile's maximum session if that is shorter."""
    profile_s = max_session_minutes * 60.0 if max_session_minutes else None
    if profile_s is None:
        return stored
    if stored is None:
        return UsageLimits(max_session_s=profile_s)
    current = stored.max_session_s if stored.max_session_s is not None else math.inf
    return UsageLimits(min(current, profile_s), stored.daily_total_s, stored.warn_before_s)


class LiveSession:
    """One open session: the log, the listeners feeding it, its limits and comfort questions."""

    def __init__(
        self,
        stack: contextlib.ExitStack,
        session: SessionHandle,
        monitor: UsageMonitor | None,
        prompter: ComfortPrompter | None,
        clock: Callable[[], float],
    ) -> None:
        self._stack = stack
        self.handle = session
        self.monitor = monitor
        self.prompter = prompter
        self.clock = clock

    @classmethod
    def open(
        cls,
        config: SessionConfig,
        state: ReadingState,
        settings: ReadingSettings,
        presenter: Presenter,
        driver: GloveHandle | None,
        speech: SpeechOutput,
        glove_name: str,
        on_limit: Callable[[], None],
    ) -> LiveSession:
        user = config.user or state.profile or "guest"
        profile = {
            "profile": state.profile,
            "reading_speed_wpm": state.speed_wpm,
            "intensity_ma": state.intensity_ma,
            "limit_ma": state.limit_ma,
            "ceiling_ma": settings.ceiling_ma,
            "max_session_minutes": settings.max_session_minutes,
            "glove": glove_name,
            "page": config.page,
            "interface": "tui",
        }
        if driver is not None:
            s = driver.settings
            profile |= {"phase_width_us": s.phase_width_us, "pulse_rate_hz": s.pulse_rate_hz}
            if driver.identity is not None:  # what the open glove applies, per electrode
                profile["electrode_gains"] = list(driver.electrode_gains)
        stack = contextlib.ExitStack()
        try:
            session = stack.enter_context(
                logged_session(
                    config.db_path, user, profile, state.mode.value, speech, config.device_id
                )
            )
            # Listeners come off before the session ends (the stack unwinds in reverse).
            pl = presenter_listener(session)
            presenter.add_listener(pl)
            stack.callback(presenter.remove_listener, pl)
            if driver is not None:
                gl = glove_listener(session)
                driver.add_listener(gl)
                stack.callback(driver.remove_listener, gl)
                session.record(ev.IntensityChanged(driver.target_ma))

            def limit_reached(_notice: ev.LimitNotice) -> None:
                if driver is None:
                    on_limit()
                    return
                ramp_down_and_stop(
                    _GloveStimulator(driver, on_limit),
                    driver.target_ma,
                    duration_s=config.limit_ramp_s,
                )

            monitor = _monitor(config, user, settings, speech, session, limit_reached)
            prompter = (
                ComfortPrompter(
                    config.comfort_interval_s,
                    speech,
                    session.record,
                    config.clock,
                    question=QUESTION if config.voice_answers else QUESTION_KEYS,
                )
                if config.comfort_interval_s
                else None
            )
        except BaseException:
            stack.close()
            raise
        if monitor is not None:
            monitor.remaining_s()  # the session's clock starts now
        return cls(stack, session, monitor, prompter, config.clock)

    def may_start(self) -> bool:
        return self.monitor is None or self.monitor.may_start()

    def limit_reached(self) -> ev.LimitNotice | None:
        return self.monitor.stopped if self.monitor is not None else None

    def tick(self, ask_comfort: bool = True) -> tuple[bool, ev.LimitNotice | None]:
        """Check the limits and whether a comfort rating is due: (asked now, warning given).

        ``ask_comfort=False`` holds a due question back (a guided calibration is asking its own);
        it is asked at the first tick after.
        """
        notice = self.monitor.tick() if self.monitor is not None else None
        if ask_comfort and self.prompter is not None and self.limit_reached() is None:
            return self.prompter.tick(), notice
        return False, notice

    def comfort_waiting(self) -> bool:
        return self.prompter is not None and self.prompter.waiting

    def answer_comfort(self, text: str, via: str = "key") -> ev.ComfortRating | None:
        return self.prompter.answer(text, via) if self.prompter is not None else None

    def close(self) -> None:
        self._stack.close()


def _monitor(
    config: SessionConfig,
    user: str,
    settings: ReadingSettings,
    speech: SpeechOutput,
    session: SessionHandle,
    on_limit: Callable[[ev.LimitNotice], None],
) -> UsageMonitor | None:
    conn = open_database(config.db_path)
    try:
        limits = session_limits(load_limits(conn, user), settings.max_session_minutes)
        used_s = used_today_s(conn, user)
    finally:
        conn.close()
    if limits is None:
        return None
    return UsageMonitor(limits, speech, on_limit, session.record, used_s, config.clock)
