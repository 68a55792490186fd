"""The Finger-Eye TUI: screens, the one key map, self-voicing and a visible, following cursor."""

from __future__ import annotations

import contextlib
import logging
import threading
from typing import Any, ClassVar

from textual import events, work
from textual._dispatch_key import dispatch_key
from textual.app import App
from textual.binding import BindingType
from textual.css.query import NoMatches
from textual.filter import Monochrome, NoColor
from textual.geometry import Offset
from textual.theme import Theme
from textual.widget import Widget
from textual.widgets import Input

from app.errors import BadInput
from app.i18n import N_, _
from app.reading import commands
from app.reading.announcer import NOTICE, Announcer
from app.reading.backend import (
    SPEED_STEP_WPM,
    CalibrationHost,
    EventKind,
    ReadingBackend,
    ReadingEvent,
)
from app.reading.calibration import CalibrationOutcome, GuidedCalibration, finish
from app.reading.clinician import PinCheck
from app.reading.phrases import (
    NEWS,
    NO_COMMAND,
    event_phrase,
    intensity_phrase,
    key_name,
    position_phrase,
    said,
    speed_phrase,
    where_phrase,
)
from app.reading.profiles import ProfileSource, TuiProfile
from app.tui import keymap
from app.tui.messages import (
    CalibrationFinished,
    CalibrationPrompt,
    Notice,
    SettingChanged,
    StateChanged,
)
from app.tui.screens.base import FingerEyeScreen
from app.tui.screens.calibration import CalibrationScreen
from app.tui.screens.clinician import ClinicianPinScreen
from app.tui.screens.comfort import ComfortScreen
from app.tui.screens.help import HelpScreen
from app.tui.screens.profiles import ProfilesScreen
from app.tui.screens.reading import ReadingScreen
from app.tui.widgets.controls import spoken_for
from app.voice.seam import VoiceSeam
from drivers.speech.base import SpeechOutput

log = logging.getLogger(__name__)

#: Reading keys that present only on the glove in braille mode, and their spoken answer there.
SILENT_IN_BRAILLE = {
    "repeat": N_("repeated on the glove"),
    "spell": N_("spelling on the glove"),
    "next": N_("next word"),
    "previous": N_("previous word"),
    "line": N_("next line"),
}

SHOW_CURSOR = "\x1b[?25h"  # DECTCEM: Textual hides the cursor; screen readers follow it

HIGH_CONTRAST = Theme(
    name="fingereye-high-contrast",
    primary="#FFFF00",
    secondary="#00FFFF",
    accent="#FFFF00",
    foreground="#FFFFFF",
    background="#000000",
    surface="#000000",
    panel="#000000",
    warning="#FFFF00",
    error="#FF6060",
    success="#00FF00",
    dark=True,
)

_SCREENS: dict[str, type[FingerEyeScreen]] = {
    "reading": ReadingScreen,
    "profiles": ProfilesScreen,
    "comfort": ComfortScreen,
    "clinician": ClinicianPinScreen,
    "help": HelpScreen,
}


class FingerEyeApp(App[int]):
    """The accessible reading app; every seam it uses is passed in (see docs/tui.md)."""

    CSS_PATH = "app.tcss"
    TITLE = "Finger-Eye"
    ENABLE_COMMAND_PALETTE = False  # its pop-up is not announced; F1 lists every command instead
    BINDINGS: ClassVar[list[BindingType]] = keymap.bindings(keymap.BOUND_KEYS)

    def __init__(
        self,
        backend: ReadingBackend,
        profiles: ProfileSource,
        pin_check: PinCheck,
        speech: SpeechOutput,
        *,
        profile_name: str | None = None,
        self_voicing: bool = True,
        show_cursor: bool = True,
        voice: VoiceSeam | None = None,
    ) -> None:
        super().__init__()
        self.voice = voice
        if self.no_color:
            # Textual greys colours out under NO_COLOR; the convention is no colour codes at all.
            self._filters = [NoColor() if isinstance(f, Monochrome) else f for f in self._filters]
        # No animated scrolling: the cursor (and a magnifier) must land on the control at once.
        self.animation_level = "none"
        self.backend = backend
        self.profiles = profiles
        self.pin_check = pin_check
        self.speech = speech
        self.profile_name = profile_name or profiles.default_name()
        # An unknown name fails here, before any screen; applied before subscribing so the
        # first thing said is the Reading screen's prompt, not the profile's settings.
        profile = self.profiles.get(self.profile_name)
        self.draft_threshold_ma: float | None = profile.threshold_ma
        self.draft_comfort_max_ma: float | None = profile.comfort_max_ma
        backend.apply(profile.reading_settings())
        self.announcer = Announcer(speech, enabled=self_voicing)
        self.show_cursor = show_cursor
        self._announced_screen: FingerEyeScreen | None = None
        self._announced_widget: Widget | None = None
        self._quiet_profile_events = 0
        self._spoke_title = False
        self._background_started = False
        self._voice_started = False
        self._page_read = threading.Event()
        self._held_news: list[str] = []
        self._stop_reading = threading.Event()
        self.clinician_unlocked = False  # the PIN was given in this run (Lock ends it)
        self.calibration: GuidedCalibration | None = None
        self.calibration_present_s = 0.5  # each stimulus of a guided calibration
        self._unsubscribe = backend.subscribe(self._on_backend_event)

    def _on_backend_event(self, event: ReadingEvent) -> None:
        self.post_message(StateChanged(event))  # thread-safe: hands the event to the UI loop

    # -- start and end --------------------------------------------------------------------------

    def on_mount(self) -> None:
        self.register_theme(HIGH_CONTRAST)
        self.theme = HIGH_CONTRAST.name
        self._reveal_cursor()
        self.push_screen(ReadingScreen())
        # The page's reading (its OCR child) starts once the first prompt is said: on a 2-core
        # board it would share the cores with this process's start and delay that prompt
        # (issue 12). A second at most, if none is said.
        self.set_timer(1.0, self._start_background)

    def _start_background(self) -> None:
        if self._background_started:
            return
        self._background_started = True
        self.load_page()
        self.present_words()
        if self.voice is not None and not self._voice_started:
            # the microphone is looked for now (no microphone is said at once, before the
            # reader is busy with the keys); the decoder waits for the page (load_page)
            self._voice_started = True
            self.voice.start(self.notice, decoder_after=self._page_read)

    @work(thread=True, name="load-page", exit_on_error=False)
    def load_page(self) -> None:
        try:
            self.backend.load()
            # the page's words change the layout under the control the cursor is on (it was
            # placed when the first prompt was said, before the page was read)
            with contextlib.suppress(RuntimeError):  # the app already gone
                self.call_from_thread(self.call_after_refresh, self.place_cursor)
        finally:
            # The voice decoder's child (about 70 MB) starts once the page's OCR child (about
            # 65 MB) is gone, so the two never take memory at once (issue 12: the whole demo
            # in 200 MB); the keys work meanwhile.
            self._page_read.set()

    @work(thread=True, name="present-words", exit_on_error=False)
    def present_words(self) -> None:
        self.backend.run(self._stop_reading)

    def stop_reading(self) -> None:
        self._stop_reading.set()

    def on_unmount(self) -> None:
        self.cancel_calibration()
        if self.voice is not None:
            self.voice.close()
        self.stop_reading()
        self._unsubscribe()
        self.announcer.close()

    def action_quit_app(self) -> None:
        self.cancel_calibration()
        self.stop_reading()
        self.announcer.silence()
        self.announcer.say(_("goodbye"))
        self._say_goodbye_then_exit()

    @work(thread=True, name="goodbye", exit_on_error=False)
    def _say_goodbye_then_exit(self) -> None:
        self.announcer.finish(timeout_s=3.0)  # heard to the end, then the app goes
        self.call_from_thread(self.exit, 0)

    # -- the terminal cursor, for BRLTTY and Speakup --------------------------------------------

    def _reveal_cursor(self) -> None:
        if self.show_cursor and self._driver is not None and not self.is_headless:
            self._driver.write(SHOW_CURSOR)
            self._driver.flush()

    def place_cursor(self, widget: Widget | None = None) -> None:
        """Put the terminal's cursor at the start of the focused control."""
        widget = widget or self.screen.focused
        if widget is None:
            return
        region = widget.content_region
        target = Offset(region.x, region.y)
        if isinstance(widget, Input):
            # At the insertion point (Textual's own placement lagged on the line below).
            column = widget.cursor_position - int(widget.scroll_offset.x)
            target = Offset(region.x + max(0, column), region.y)
        if target != self.cursor_position:
            self.cursor_position = target
            widget.refresh()  # the cursor moves with the next frame written

    def on_input_changed(self, _event: Input.Changed) -> None:
        self.call_after_refresh(self.place_cursor)

    def on_resize(self, _event: events.Resize) -> None:
        self.call_after_refresh(self.place_cursor)

    # -- self-voicing --------------------------------------------------------------------------

    def announce(self, text: str) -> None:
        self.announcer.say(text)

    def on_descendant_focus(self, event: events.DescendantFocus) -> None:
        self.place_cursor(event.widget)
        self.call_after_refresh(self.place_cursor)
        screen = self.screen
        if event.widget is self._announced_widget and screen is self._announced_screen:
            return  # focus given again to the same control: saying it twice would cut it off
        self._announced_widget = event.widget
        text = spoken_for(event.widget)
        if isinstance(screen, FingerEyeScreen) and screen is not self._announced_screen:
            text = f"{screen.spoken_title()}. {text}"
            self._announced_screen = screen
        self.announce(text)
        self._release_news()

    def screen_arrived(self, screen: FingerEyeScreen) -> None:
        """Called when a screen becomes active; says its title if no focus change will."""
        self._announced_screen = None

        def announce_if_silent() -> None:
            if self.screen is screen and self._announced_screen is not screen:
                self._announced_screen = screen
                self._announced_widget = screen.focused
                focused = f". {spoken_for(screen.focused)}" if screen.focused else ""
                self.announce(f"{screen.spoken_title()}{focused}")
                self._release_news()
                self.place_cursor()

        self.set_timer(0.05, announce_if_silent)

    def _release_news(self) -> None:
        self._spoke_title = True
        self._start_background()
        for phrase in self._held_news:
            self.announcer.say(phrase, kind=NOTICE)
        self._held_news.clear()

    def action_where_am_i(self) -> None:
        """F6: the screen, the focus, the state (reading, paused, stopped, lost), word, line."""
        screen = self.screen
        title = (
            _("{title} screen").format(title=screen.title_text)
            if isinstance(screen, FingerEyeScreen)
            else ""
        )
        focused = spoken_for(screen.focused) if screen.focused else _("nothing focused")
        run = self.calibration
        st = self.backend.state()
        where = (
            _("guided calibration running, trial {number}").format(number=run.trial_number)
            if run is not None
            else where_phrase(st)
        )
        self.announce(f"{title}. {focused}. {where}")

    def action_last_message(self) -> None:
        """F7: the last notice again (page ready, no microphone, a limit), else the last answer."""
        notice = self.announcer.last_notice
        last = _("last notice: {notice}").format(notice=notice) if notice else None
        self.announce(last or self.announcer.last_message or _("nothing has been said yet"))

    # -- every key gets an answer ----------------------------------------------------------------

    async def _on_key(self, event: events.Key) -> None:
        # Textual's own: the bindings, then key_ methods; a key nothing took gets an answer
        # rather than silence ("Z: no command; F1 lists the keys").
        event.prevent_default()  # Textual's App._on_key would run the bindings a second time
        if await self._check_bindings(event.key):
            return
        if not await dispatch_key(self, event):
            self.no_command(event.key)

    def no_command(self, key: str) -> None:
        if key in ("shift", "ctrl", "alt") or key.startswith("mouse"):
            return
        self.announce(f"{key_name(key)}: {_(NO_COMMAND)}")

    def action_focus_next(self) -> None:
        before = self.screen.focused
        super().action_focus_next()
        self._same_focus(before)

    def action_focus_previous(self) -> None:
        before = self.screen.focused
        super().action_focus_previous()
        self._same_focus(before)

    def _same_focus(self, before: Widget | None) -> None:
        """Tab on a screen with one control: say it again rather than nothing."""
        if self.screen.focused is before:
            what = spoken_for(before) if before is not None else _("nothing to focus")
            self.announce(_("{what}, the only control here").format(what=what))

    def action_toggle_self_voicing(self) -> None:
        if self.announcer.enabled:
            self.announce(_("self-voicing off"))
            self.announcer.enabled = False  # the message above is still spoken
        else:
            self.announcer.enabled = True
            self.announce(_("self-voicing on"))

    def action_help(self) -> None:
        self.action_show("help")  # a list of lines, each said as focus reaches it

    # -- screens -------------------------------------------------------------------------------

    def action_show(self, screen_id: str) -> None:
        current = self.screen
        if isinstance(current, FingerEyeScreen) and screen_id == current.SCREEN_ID:
            self._announced_screen = None
            self.screen_arrived(current)
            return
        if screen_id == "reading":
            while len(self.screen_stack) > 2:
                self.pop_screen()
            return
        screen = _SCREENS[screen_id]()
        if isinstance(current, ReadingScreen):
            self.push_screen(screen)
        else:
            self.switch_screen(screen)

    def action_go_back(self) -> None:
        if len(self.screen_stack) > 2:
            self.pop_screen()
        else:
            self.announce(_("Reading is the first screen. Control Q quits"))

    # -- reading commands ----------------------------------------------------------------------

    def action_emergency_stop(self) -> None:
        self.backend.emergency_stop()

    def action_command(self, command_id: str) -> None:
        """A reading key: the shared command table's entry (the plain mode uses it too)."""
        self.run_command(command_id)

    def run_command(self, command_id: str) -> None:
        before = self.backend.state()
        commands.READING[command_id](self.backend)
        if command_id in SILENT_IN_BRAILLE and not before.mode.has_audio:
            # In braille alone the word goes to the glove only: the key still gets an answer.
            self._answer_after_word(command_id, before.word_index)

    def _answer_after_word(self, command_id: str, index_before: int, tries: int = 0) -> None:
        st = self.backend.state()
        moved = st.word_index != index_before
        if command_id in ("next", "previous", "line") and not moved and tries < 10:
            self.set_timer(
                0.03, lambda: self._answer_after_word(command_id, index_before, tries + 1)
            )
            return
        if command_id in ("next", "previous", "line") and not moved:
            return  # a limit (first word, last line) was said instead
        if not st.stimulation_on or st.question:
            return  # refused: the refusal is said
        self.announce(f"{_(SILENT_IN_BRAILLE[command_id])}, {position_phrase(st)}")

    def action_level(self, level: int) -> None:
        commands.digit(self.backend, level)  # 1-5 answer a waiting comfort question

    def action_push_to_talk(self) -> None:
        problem = commands.push_to_talk(self.voice)
        if problem:
            self.announce(problem)
        # Listening: the app keeps quiet so the microphone hears the user, not the app.

    def notice(self, text: str) -> None:
        """News from any thread (e.g. no microphone), spoken in its turn."""
        self.post_message(Notice(text))

    def on_notice(self, message: Notice) -> None:
        if self._announced_screen is None and not self._spoke_title:
            self._held_news.append(message.text)
        else:
            self.announcer.say(message.text, kind=NOTICE)

    def action_help_quit(self) -> None:
        # Textual only shows a silent pop-up for Control C; say it too.
        self.announce(_("Control C does not quit: press Control Q to quit"))
        super().action_help_quit()

    def on_button_pressed(self, event: Any) -> None:
        command_id = commands.BUTTONS.get(event.button.id)
        if command_id is not None:
            self.run_command(command_id)

    def on_setting_changed(self, message: SettingChanged) -> None:
        st = self.backend.state()
        if message.setting_id == "mode":
            if message.step:
                commands.next_mode(self.backend, message.step)
            else:
                self.announce(_("mode {mode}").format(mode=said(st.mode)))
        elif message.setting_id == "speed":
            if message.step:
                commands.change_speed(self.backend, SPEED_STEP_WPM * message.step)
            else:
                self.announce(speed_phrase(st))
        elif message.setting_id == "braille-code":
            if message.step:
                commands.toggle_grade(self.backend)
            else:
                commands.toggle_code(self.backend)
        elif message.setting_id == "intensity":
            if message.step > 0:
                self.backend.stronger()
            elif message.step < 0:
                self.backend.weaker()
            else:
                self.announce(intensity_phrase(st))

    def on_state_changed(self, message: StateChanged) -> None:
        for screen in self.screen_stack:  # screens underneath are current when they come back
            show = getattr(screen, "show_state", None)
            if callable(show):
                # A screen not composed yet shows the state from its own on_mount.
                with contextlib.suppress(NoMatches):
                    show(message.event.state)
        if message.event.kind is EventKind.PROFILE and self._quiet_profile_events:
            self._quiet_profile_events -= 1  # a save the user was already told about
            return
        phrase = event_phrase(message.event)
        if not phrase:
            pass
        elif message.event.kind in NEWS:
            # News nobody asked for (the page is ready) waits its turn, and never comes before
            # the first screen's title: that is what a user hears first.
            if self._announced_screen is None and not self._spoke_title:
                self._held_news.append(phrase)
            else:
                self.announcer.say(phrase, kind=NOTICE)
        else:
            self.announcer.say(phrase)
        self.call_after_refresh(self.place_cursor)

    # -- profiles and ceilings ------------------------------------------------------------------

    def current_profile(self) -> TuiProfile:
        return self.profiles.get(self.profile_name)

    def use_profile(self, name: str) -> None:
        profile = commands.use_profile(self.profiles, name, self.backend)
        self.remember_profile(profile)

    def remember_profile(self, profile: TuiProfile) -> None:
        self.profile_name = profile.name
        self.draft_threshold_ma = profile.threshold_ma
        self.draft_comfort_max_ma = profile.comfort_max_ma

    def save_comfort(self) -> None:
        try:
            updated = commands.save_comfort(
                self.profiles,
                self.profile_name,
                self.backend,
                self.draft_threshold_ma,
                self.draft_comfort_max_ma,
            )
        except BadInput as exc:
            self.announce(_("not saved: {reason}").format(reason=exc))
            return
        self._quiet_profile_events += 1
        self.backend.apply(updated.reading_settings())
        self.announce(_("saved to profile {name}").format(name=updated.name))

    def save_ceilings(self, max_intensity_ma: float, max_session_minutes: int) -> str:
        # Only reachable after the PIN (the Clinician screen).
        updated = commands.save_ceilings(
            self.profiles, self.profile_name, max_intensity_ma, max_session_minutes
        )
        self._quiet_profile_events += 1
        self.backend.apply(updated.reading_settings())
        return commands.ceilings_phrase(updated)

    # -- the guided calibration (app/reading/calibration.py; its screen: screens/calibration.py)

    @property
    def calibration_running(self) -> bool:
        return self.calibration is not None

    def begin_calibration(self, method: str, electrode: int | None = None) -> None:
        """Start a run for the profile in use (its screen is only reached after the PIN)."""
        if self.calibration is not None:
            self.announce(_("the calibration is running already"))
            return
        backend = self.backend
        if not isinstance(backend, CalibrationHost):
            self.announce(_("guided calibration is not possible with this reading backend"))
            return

        def prompt(text: str) -> None:  # the worker's thread: post_message is thread-safe
            self.post_message(CalibrationPrompt(text, run.level_ma, run.trial_number))

        run = GuidedCalibration(
            backend,
            self.current_profile(),
            method,
            electrode,
            on_prompt=prompt,
            present_s=self.calibration_present_s,
        )
        self.calibration = run
        screen = self._calibration_screen()
        if screen is not None:
            with contextlib.suppress(NoMatches):
                screen.show_running()
        where = "" if electrode is None else _(", dot {dot} alone").format(dot=electrode)
        self.announce(
            _(
                "guided calibration{where}, {method}, up to {limit} milliamps."
                " Feel the glove, then answer Y for yes or N for no. Escape cancels"
            ).format(where=where, method=method, limit=f"{run.ceiling_ma:g}")
        )
        self._run_calibration(run)

    @work(thread=True, name="guided-calibration", exit_on_error=False)
    def _run_calibration(self, run: GuidedCalibration) -> None:
        try:
            outcome = run.run()
        except Exception as exc:  # never leave the screen waiting on a run that died
            log.exception("guided calibration failed")
            outcome = CalibrationOutcome(
                None, f"Guided calibration failed: {exc}; nothing was stored.", "error"
            )
        self.post_message(CalibrationFinished(outcome))

    def answer_calibration(self, yes: bool, via: str = "key") -> None:
        run = self.calibration
        if run is None:
            self.announce(_("no calibration is running: Start calibration begins one"))
        elif not run.answer(yes, via):
            self.announce(_("wait for the question"))

    def cancel_calibration(self) -> None:
        if self.calibration is not None:
            self.calibration.cancel("cancel")

    def _calibration_screen(self) -> CalibrationScreen | None:
        for screen in self.screen_stack:
            if isinstance(screen, CalibrationScreen):
                return screen
        return None

    def on_calibration_prompt(self, message: CalibrationPrompt) -> None:
        if self.calibration is None:
            return  # a question of a run already over
        screen = self._calibration_screen()
        focused = False
        if screen is not None:
            with contextlib.suppress(NoMatches):
                focused = screen.show_prompt(message.text, message.trial, message.level_ma)
        if not focused:  # else the question is said as focus arrives on it
            self.announce(message.text)
        self.call_after_refresh(self.place_cursor)

    def on_calibration_finished(self, message: CalibrationFinished) -> None:
        self.calibration = None
        text, profile = finish(message.outcome, self.profiles, self.profile_name, self.pin_check)
        if profile is not None:
            self.draft_threshold_ma = profile.threshold_ma
            self.draft_comfort_max_ma = profile.comfort_max_ma
            self._quiet_profile_events += 1  # said below, with the result
            self.backend.apply(profile.reading_settings())
        screen = self._calibration_screen()
        if screen is not None:
            with contextlib.suppress(NoMatches):
                screen.show_result(text)
        self.announce(text)
