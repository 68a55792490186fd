"""`fingereye tui --plain`: the TUI's commands, one line in and lines out, no screen redraws.

For screen readers and braille displays that read a terminal line by line: nothing is ever
redrawn or moved, every change is one new line, and the commands are the TUI's key map (the key's
id is the command word, its letter an alias).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import TextIO

from app.errors import BadInput, ExitCode
from app.i18n import _
from app.plain.clinician import ClinicianCommands
from app.plain.line_input import Entry, LineInput
from app.reading import commands
from app.reading.announcer import MORE, NOTICE, Announcer
from app.reading.backend import EventKind, ReadingBackend, ReadingEvent, ReadingMode
from app.reading.clinician import PinCheck
from app.reading.phrases import (
    NEWS,
    NO_COMMAND_PLAIN,
    event_phrase,
    intensity_phrase,
    key_name,
    profiles_count,
    status_phrase,
    where_phrase,
)
from app.reading.profiles import ProfileSource
from app.tui import keymap
from app.voice.seam import VoiceSeam
from drivers.cells import to_unicode
from drivers.speech.base import SpeechOutput

TOGETHER_S = 0.3  # a command this soon after the one before was typed together with it

#: Commands that take a value, beyond the key map (said by ``help``).
ARGUMENT_COMMANDS: tuple[tuple[str, str], ...] = (
    ("mode braille|audio|both", "Choose the output mode"),
    ("speed WPM", "Set the reading speed in words per minute"),
    ("intensity MA", "Set the intensity in milliamps (never above the ceiling)"),
    ("level 1-10", "Set the intensity to that tenth of the ceiling (keys 1 to 9 and 0)"),
    ("profile NAME|NUMBER", "Use a profile"),
    ("create NAME / duplicate NAME", "Profiles: a new profile, or a copy of the one in use"),
    ("rename NAME / delete NAME", "Profiles: rename the one in use; delete another (twice)"),
    ("grade 1|2 / code ueb|ebae", "Braille grade and code (G and C switch them)"),
    ("status", "Say where reading is and every setting"),
    ("threshold", "Comfort: mark the intensity now as the perception threshold"),
    ("comfort-max", "Comfort: mark the intensity now as the comfort maximum"),
    ("save", "Comfort: save the marked values to the profile"),
    ("ceiling MA / session MINUTES", "Clinician, after the PIN: set the ceilings; lock ends"),
    ("charts", "Clinician (PIN): the user's sessions, one summary line per chart"),
    (
        "calibrate [staircase|bisection] [dot N]",
        "Comfort, clinician (PIN): guided calibration on the glove (the whole cell, stored in "
        "the profile, or dot N alone)",
    ),
    ("y / n", "Calibration: answer yes or no after each stimulus; cancel ends it"),
)


class PlainApp(ClinicianCommands):
    """The line-by-line interface over the same seams as the TUI."""

    def __init__(
        self,
        backend: ReadingBackend,
        profiles: ProfileSource,
        pin_check: PinCheck,
        speech: SpeechOutput,
        *,
        profile_name: str | None = None,
        self_voicing: bool = True,
        voice: VoiceSeam | None = None,
    ) -> None:
        self.voice = voice
        self.backend = backend
        self.profiles = profiles
        self.pin_check = pin_check
        self.announcer = Announcer(speech, enabled=self_voicing)
        self.profile_name = profile_name or profiles.default_name()
        profile = profiles.get(self.profile_name)
        backend.apply(profile.reading_settings())
        self.threshold_ma = profile.threshold_ma
        self.comfort_max_ma = profile.comfort_max_ma
        self.screen = "reading"
        self.clinician_unlocked = False
        self.calibration = None
        self._out: TextIO | None = None
        self._in: TextIO | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._quit = False
        self._input: LineInput | None = None
        self._together = False  # the command being run was typed together with the one before
        self._first_line = True  # the next line printed is a command's first (its answer)
        self._confirm_delete = ""
        self._last_take_s = 0.0
        self._commands = self._command_table()

    # -- output --------------------------------------------------------------------------------

    def line(
        self, text: str, speak: bool = True, interrupt: bool = True, kind: str | None = None
    ) -> None:
        """Print one line above the input line (and speak it when self-voicing).

        A command's first line is its answer; the lines after it, and the answers to commands
        typed together, follow it rather than cutting it off (the next key stops them)."""
        with self._lock:
            if self._input is not None:
                self._input.write_line(text)
            elif self._out is not None:
                self._out.write(text + "\n")
                self._out.flush()
        if not speak:
            return
        if kind is None:
            if not interrupt:
                kind = NOTICE
            elif self._first_line and not self._together:
                kind = None  # an answer
            else:
                kind = MORE
            self._first_line = False
        self.announcer.say(text, kind=kind)

    def _on_event(self, event: ReadingEvent) -> None:
        if event.kind is EventKind.WORD and event.detail:
            st = event.state
            # The word is presented by the backend (braille, speech); the line is for the display.
            self.line(
                _("word: {word}").format(word=st.word) + f"  {to_unicode(st.cells)}", speak=False
            )
            return
        if event.kind is EventKind.SPELL:
            self.line(_("spelling: {letters}").format(letters=event.detail), speak=False)
            return
        if event.kind is EventKind.STATUS:
            # Spoken by the session's prompter and limit monitor themselves: printed only.
            if event.detail == "comfort question":
                self.line(
                    _("comfort: how comfortable is the stimulation? Type 1 to 5"), speak=False
                )
            elif event.detail.startswith("reading time:"):
                self.line(event.detail, speak=False)
            return
        phrase = event_phrase(event)
        if phrase:
            # A change a command made is its answer (or follows it); news waits its turn.
            self.line(phrase, kind=NOTICE if event.kind in NEWS else None)

    # -- the loop ------------------------------------------------------------------------------

    def run(self, stdin: TextIO, stdout: TextIO) -> int:
        self._in, self._out = stdin, stdout
        unsubscribe = self.backend.subscribe(self._on_event)
        workers = [
            threading.Thread(target=self.backend.load, name="load-page", daemon=True),
            threading.Thread(
                target=self.backend.run, args=(self._stop,), name="present-words", daemon=True
            ),
        ]
        for w in workers:
            w.start()
        self.line(
            _(
                "Finger-Eye, plain mode. Reading. Type a command and Enter: p reads, "
                "help lists every command, quit ends."
            )
        )
        if self.voice is not None:
            self.voice.start(self.notice)
        code = ExitCode.OK
        reader = LineInput(stdin, stdout, on_key_typed=self._key_typed)
        self._input = reader if reader.interactive else None
        try:
            with reader.terminal():
                while not self._quit:
                    entry = reader.read()
                    if entry is None:  # end of input: leave as if the user typed quit
                        break
                    self.take(entry)
        except KeyboardInterrupt:
            self.backend.emergency_stop()
            code = ExitCode.INTERRUPTED
        finally:
            self._end_calibration()
            if self.voice is not None:
                self.voice.close()
            self._stop.set()
            unsubscribe()
            for w in workers:
                w.join(timeout=2.0)
            self.announcer.finish(timeout_s=3.0)  # "goodbye" heard to the end
            self._input = None
            self.announcer.close()
        return int(code)

    def _key_typed(self) -> None:
        """A key pressed: what is being said stops, as in a screen reader (notices wait on)."""
        self.announcer.silence()

    def take(self, entry: Entry) -> None:
        """One entry: a key acting at once (F1, Control X) or a typed line."""
        now = time.monotonic()
        # Typed together (a burst, or right after the one before): answers follow each other.
        self._together = entry.together or now - self._last_take_s < TOGETHER_S
        self._last_take_s = now
        self._first_line = True
        if entry.key:
            self.key(entry.key)
        else:
            self.handle(entry.text)

    def key(self, key: str) -> None:
        """A key the line does not carry: the key map's command, else an answer saying so."""
        if key.startswith("unknown:"):
            self.line(f"{key.removeprefix('unknown:')}: {_(NO_COMMAND_PLAIN)}")
            return
        if key in ("up", "down"):
            self.line(f"{key_name(key)}: {_('no earlier line typed')}")
            return
        if key == "ctrl+q":
            self.quit()
            return
        for k in keymap.GLOBAL_KEYS:
            if key in k.keys.split(","):
                self._commands[k.id]("")
                return
        self.line(f"{key_name(key)}: {_(NO_COMMAND_PLAIN)}")

    def handle(self, text: str) -> None:
        """Run one typed command."""
        if not text:
            return
        word, _sep, arg = text.partition(" ")
        if self.calibration is not None and self._calibration_line(word.lower()):
            return
        command = self._commands.get(word.lower())
        if command is None:
            self.line(_("unknown command {word}: type help for the list").format(word=repr(word)))
            return
        try:
            command(arg.strip())
        except BadInput as exc:
            self.line(str(exc))
        except ValueError:
            example = EXAMPLES.get(word.lower(), "5")
            self.line(
                _("{word} needs a number, for example: {word} {example}").format(
                    word=word, example=example
                )
            )

    # -- commands ------------------------------------------------------------------------------

    def _command_table(self) -> dict[str, Callable[[str], None]]:
        b = self.backend
        by_id: dict[str, Callable[[str], None]] = {
            "help": lambda _a: self.help(),
            "reading": lambda _a: self.go("reading"),
            "profiles": lambda _a: self.go("profiles"),
            "comfort": lambda _a: self.go("comfort"),
            "clinician": lambda _a: self.clinician(),
            "where": lambda _a: self.where(),
            "last": lambda _a: self.last_message(),
            "voice": lambda _a: self.toggle_voice(),
            "talk": lambda _a: self.talk(),
            "back": lambda _a: self.go("reading"),
            "quit": lambda _a: self.quit(),
            # The reading commands do what the TUI's keys do: the same table.
            **{cid: _without_value(run, b) for cid, run in commands.READING.items()},
            "mode": self.mode,  # with a value it names the mode
            "calibrate": self.calibrate,
        }
        table: dict[str, Callable[[str], None]] = {}
        for key in keymap.GLOBAL_KEYS + keymap.READING_KEYS + keymap.COMFORT_KEYS:
            handler = by_id[key.id]
            table[key.id] = handler
            for alias in key.aliases:
                table[alias] = handler
            for k in key.keys.split(","):
                char = _typed(k)
                if char:
                    table[char] = handler
        for n in range(1, 11):  # the digit keys of the TUI: intensity levels
            table[str(n % 10)] = lambda _a, n=n: commands.digit(b, n)  # type: ignore[misc]
        table.update(
            {
                "go": lambda _a: b.start(),
                "start": lambda _a: b.start(),
                "resume": lambda _a: b.resume(),
                "pause": lambda _a: b.pause(),
                "speed": lambda a: b.set_speed(int(a)),
                "grade": self.grade,
                "code": self.code,
                "create": lambda a: self.profile_action("create", a),
                "new": lambda a: self.profile_action("create", a),
                "duplicate": lambda a: self.profile_action("duplicate", a),
                "copy": lambda a: self.profile_action("duplicate", a),
                "rename": lambda a: self.profile_action("rename", a),
                "delete": lambda a: self.profile_action("delete", a),
                "intensity": lambda a: b.set_intensity(float(a)),
                "level": lambda a: self.level(int(a)),
                "profile": self.use_profile,
                "status": lambda _a: self.line(status_phrase(b.state())),
                "threshold": lambda _a: self.mark("threshold"),
                "comfort-max": lambda _a: self.mark("comfort maximum"),
                "save": lambda _a: self.save_comfort(),
                "ceiling": lambda a: self.set_ceiling(intensity_ma=float(a)),
                "session": lambda a: self.set_ceiling(minutes=int(a)),
                "lock": lambda _a: self.lock(),
                "charts": lambda _a: self.charts(),
                # Only a running calibration takes these (handled before this table).
                **dict.fromkeys(
                    ("y", "yes", "no", "cancel"),
                    lambda _a: self.line(_("no calibration is running")),
                ),
                "q": lambda _a: self.quit(),
            }
        )
        # "g" stays the guided calibration (as before: scripts use it); the grade is `grade`.
        table["g"] = self.calibrate
        return table

    def help(self) -> None:
        self.line(_("Commands (word or key, then Enter; any key stops the list being read):"))
        for key in keymap.GLOBAL_KEYS + keymap.READING_KEYS + keymap.COMFORT_KEYS:
            typed = [
                c
                for c in (_typed(k) for k in key.keys.split(","))
                if c and self._commands.get(c) is self._commands.get(key.id)  # "g" is calibrate
            ]
            fkeys = [k.upper() for k in key.keys.split(",") if k.startswith("f")]
            alias = ", ".join([*typed, *key.aliases, *fkeys])
            self.line(f"{key.id}{f' ({alias})' if alias else ''}: {_(key.description)}")
        for usage, what in ARGUMENT_COMMANDS:
            self.line(f"{usage}: {what}")

    def go(self, screen: str) -> None:
        self.screen = screen
        if screen == "reading":
            self.line(_("Reading. {status}").format(status=status_phrase(self.backend.state())))
        elif screen == "profiles":
            names = self.profiles.names()
            self.line(
                _(
                    "Profiles: {profiles}. Type profile and a name or number; "
                    "create, duplicate, rename or delete and a name."
                ).format(profiles=profiles_count(len(names)))
            )
            for i, name in enumerate(names, start=1):
                in_use = _(", in use") if name == self.profile_name else ""
                summary = self.profiles.get(name).summary()
                self.line(f"{i}. {name}{in_use}: {summary}")
        elif screen == "comfort":
            st = self.backend.state()
            self.line(
                _(
                    "Comfort. {intensity} of at most {limit}. Threshold {threshold}, comfort"
                    " maximum {comfort}. stronger, weaker, threshold, comfort-max, save, calibrate."
                ).format(
                    intensity=intensity_phrase(st),
                    limit=f"{st.limit_ma:g}",
                    threshold=_ma(self.threshold_ma),
                    comfort=_ma(self.comfort_max_ma),
                )
            )

    def mode(self, arg: str) -> None:
        if not arg:
            commands.next_mode(self.backend)
            return
        try:
            self.backend.set_mode(ReadingMode(arg.lower()))
        except ValueError:
            self.line(_("mode {mode} is not braille, audio or both").format(mode=repr(arg)))

    def level(self, level: int) -> None:
        if not 1 <= level <= 10:
            self.line(_("level {level} is not between 1 and 10").format(level=level))
            return
        commands.set_level(self.backend, level)

    def use_profile(self, arg: str) -> None:
        names = self.profiles.names()
        name = names[int(arg) - 1] if arg.isdigit() and 0 < int(arg) <= len(names) else arg
        profile = commands.use_profile(self.profiles, name, self.backend)
        self.profile_name = profile.name
        self.threshold_ma, self.comfort_max_ma = profile.threshold_ma, profile.comfort_max_ma

    def mark(self, what: str) -> None:
        value = self.backend.state().intensity_ma
        if what == "threshold":
            self.threshold_ma = value
        else:
            self.comfort_max_ma = value
        self.line(f"{what} {value:g} milliamps, not yet saved")

    def save_comfort(self) -> None:
        try:
            profile = commands.save_comfort(
                self.profiles,
                self.profile_name,
                self.backend,
                self.threshold_ma,
                self.comfort_max_ma,
            )
        except BadInput as exc:
            self.line(_("not saved: {reason}").format(reason=exc))
            return
        self.backend.apply(profile.reading_settings())
        self.line(_("saved to profile {name}").format(name=profile.name))

    def talk(self) -> None:
        problem = commands.push_to_talk(self.voice)
        if problem:
            self.line(problem)
        # Listening: nothing is said, so the microphone hears the user rather than the app.

    def notice(self, text: str) -> None:
        """News from any thread (no microphone), printed and spoken in its turn."""
        self.line(text, kind=NOTICE)

    def toggle_voice(self) -> None:
        if self.announcer.enabled:
            self.line(_("self-voicing off"))
            self.announcer.enabled = False
        else:
            self.announcer.enabled = True
            self.line(_("self-voicing on"))

    def quit(self) -> None:
        self._end_calibration()
        self._quit = True
        self.line(_("goodbye"))  # heard to its end before the app goes (run() waits for it)

    def last_message(self) -> None:
        notice = self.announcer.last_notice
        last = _("last notice: {notice}").format(notice=notice) if notice else None
        self.line(last or self.announcer.last_message or _("nothing said yet"))

    def where(self) -> None:
        st = self.backend.state()
        self.line(f"{self.screen} screen. {where_phrase(st)}")

    def grade(self, arg: str) -> None:
        st = self.backend.state()
        if not arg:
            commands.toggle_grade(self.backend)
        elif arg.strip() in ("1", "2"):
            self.backend.set_braille(int(arg), st.braille_code)
        else:
            self.line(_("grade {grade} is not 1 or 2").format(grade=repr(arg)))

    def code(self, arg: str) -> None:
        st = self.backend.state()
        if not arg:
            commands.toggle_code(self.backend)
        elif arg.strip().lower() in ("ueb", "ebae"):
            self.backend.set_braille(st.braille_grade, arg.strip().lower())
        else:
            self.line(_("code {code} is not UEB or EBAE").format(code=repr(arg)))

    def profile_action(self, action: str, name: str) -> None:
        current = self.profiles.get(self.profile_name)
        clinician = self.clinician_unlocked
        if action == "create":
            new = commands.create_profile(self.profiles, name, current, clinician)
            self.line(
                _("created profile {name}: {summary}. profile {name} uses it").format(
                    name=new.name, summary=new.summary()
                )
            )
        elif action == "duplicate":
            new = commands.duplicate_profile(self.profiles, name, current, clinician)
            self.line(_("duplicated {old} as {new}").format(old=current.name, new=new.name))
        elif action == "rename":
            new = commands.rename_profile(self.profiles, current, name, clinician)
            self.use_profile(new.name)
            self.line(_("renamed {old} to {new}, in use").format(old=current.name, new=new.name))
        else:
            stored = commands.delete_profile_check(self.profiles, name, self.profile_name)
            if self._confirm_delete != stored:
                self._confirm_delete = stored
                self.line(
                    _("delete {name}? Type delete {name} again to delete it").format(name=stored)
                )
                return
            self._confirm_delete = ""
            commands.delete_profile(self.profiles, stored, self.profile_name, clinician)
            self.line(
                _("deleted profile {name}; {profiles}").format(
                    name=stored, profiles=commands.profiles_phrase(self.profiles)
                )
            )


#: For "speed needs a number, for example: speed 90".
EXAMPLES = {"speed": "90", "intensity": "2.5", "level": "5", "ceiling": "3", "session": "45"}


def _without_value(
    run: Callable[[ReadingBackend], None], backend: ReadingBackend
) -> Callable[[str], None]:
    """A shared reading command as a plain-mode command (it takes no value)."""
    return lambda _arg: run(backend)


def _typed(key: str) -> str:
    """The character a Textual key name types, or '' for keys a line cannot carry (F1...)."""
    names = {"full_stop": ".", "comma": ",", "plus": "+", "equals_sign": "=", "minus": "-"}
    if key in names:
        return names[key]
    return key if len(key) == 1 else ""


def _ma(value: float | None) -> str:
    return _("not measured") if value is None else _("{value} milliamps").format(value=f"{value:g}")
