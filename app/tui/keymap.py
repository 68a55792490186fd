"""The one key map: every key of the TUI, its id, action and description.

The plain mode takes its commands from the same table (the id is the command word, the key an
alias), and F1 lists and speaks it, so the three can never disagree.
"""

from __future__ import annotations

from dataclasses import dataclass

from textual.binding import Binding, BindingType

from app.i18n import N_, _, current_language


@dataclass(frozen=True)
class Key:
    id: str  # also the plain mode's command word
    keys: str  # Textual key names, comma separated
    action: str  # Textual action
    description: str  # what the key does, as spoken by F1
    spoken: str  # how the key is said, e.g. "Control X"
    scope: str = "everywhere"  # "everywhere" or the screen it belongs to
    priority: bool = False  # also works while typing in a field
    aliases: tuple[str, ...] = ()  # extra words the plain mode accepts
    group: str = ""  # keys of one group share one help line (the digits)

    def binding(self) -> Binding:
        return Binding(
            self.keys,
            self.action,
            self.description,
            show=False,  # the screens write their key hint out in full (widgets.KeyHint)
            key_display=self.display,
            priority=self.priority,
            id=self.id,
        )

    @property
    def display(self) -> str:
        return self.spoken.replace("Control ", "^").split(" or ")[0]


GLOBAL_KEYS: tuple[Key, ...] = (
    Key("help", "f1", "app.help", N_("Help: list and speak every key"), N_("F1")),
    Key("reading", "f2", "app.show('reading')", N_("Reading screen"), N_("F2")),
    Key("profiles", "f3", "app.show('profiles')", N_("Profiles screen"), N_("F3")),
    Key(
        "comfort", "f4", "app.show('comfort')", N_("Comfort screen: adjust the intensity"), N_("F4")
    ),
    Key(
        "clinician", "f5", "app.show('clinician')", N_("Clinician screen, needs the PIN"), N_("F5")
    ),
    Key(
        "where",
        "f6",
        "app.where_am_i",
        N_(
            "Where am I: the screen, the focus, reading or paused or stopped, the word and the line"
        ),
        N_("F6"),
    ),
    Key(
        "last",
        "f7",
        "app.last_message",
        N_("Repeat the last message (the last notice, such as page ready)"),
        N_("F7"),
        aliases=("again", "last-message"),
    ),
    Key(
        "voice",
        "f9",
        "app.toggle_self_voicing",
        N_("Self-voicing on or off"),
        N_("F9"),
        aliases=("self-voicing",),
    ),
    Key(
        "talk",
        "f8",
        "app.push_to_talk",
        N_("Voice: listen for one spoken command (stop is always heard)"),
        N_("F8"),
        aliases=("listen",),
    ),
    Key(
        "stop",
        "ctrl+x,f12",
        "app.emergency_stop",
        N_("Emergency stop: stimulation off now"),
        N_("Control X or F12"),
        priority=True,
        aliases=("x", "halt"),
    ),
    Key("back", "escape", "app.go_back", N_("Back to the previous screen"), N_("Escape")),
    Key(
        "quit", "ctrl+q", "app.quit_app", N_("Quit Finger-Eye"), N_("Control Q"), aliases=("exit",)
    ),
)

READING_KEYS: tuple[Key, ...] = (
    Key(
        "play",
        "p",
        "app.command('play')",
        N_("Start, pause or resume reading"),
        N_("P"),
        "reading",
        aliases=("go", "start", "pause", "resume"),
    ),
    Key("repeat", "r", "app.command('repeat')", N_("Repeat the word"), N_("R"), "reading"),
    Key("spell", "s", "app.command('spell')", N_("Spell the word"), N_("S"), "reading"),
    Key("next", "n", "app.command('next')", N_("Next word"), N_("N"), "reading"),
    Key(
        "previous",
        "b",
        "app.command('previous')",
        N_("Previous word"),
        N_("B"),
        "reading",
        aliases=("back-word", "prev"),
    ),
    Key("line", "l", "app.command('line')", N_("Next line"), N_("L"), "reading"),
    Key(
        "mode",
        "m",
        "app.command('mode')",
        N_("Output mode: braille, audio or both"),
        N_("M"),
        "reading",
    ),
    Key("grade", "g", "app.command('grade')", N_("Braille grade 1 or 2"), N_("G"), "reading"),
    Key("code", "c", "app.command('code')", N_("Braille code: UEB or EBAE"), N_("C"), "reading"),
    Key(
        "faster",
        "full_stop",
        "app.command('faster')",
        N_("Faster reading"),
        N_("Period"),
        "reading",
    ),
    Key("slower", "comma", "app.command('slower')", N_("Slower reading"), N_("Comma"), "reading"),
    Key(
        "stronger",
        "plus,equals_sign",
        "app.command('stronger')",
        N_("Stronger stimulation"),
        N_("Plus"),
        "reading",
        aliases=("up",),
    ),
    Key(
        "weaker",
        "minus",
        "app.command('weaker')",
        N_("Weaker stimulation"),
        N_("Minus"),
        "reading",
        aliases=("down",),
    ),
)

#: Digits 1-9 and 0 set the intensity to that tenth of the limit (as the voice's "one" to "ten").
LEVEL_KEYS: tuple[Key, ...] = tuple(
    Key(
        f"level-{n}",
        str(n % 10),
        f"app.level({n})",
        f"Intensity level {n} of 10",
        str(n % 10),
        "reading",
        group="level",
    )
    for n in range(1, 11)
)
#: Said after the keys when the app speaks another language (voice commands stay English).
VOICE_COMMANDS_NOTICE = N_("Voice commands stay in English.")
LEVEL_HELP = N_("1 to 9, and 0 for 10: Intensity level, in tenths of the ceiling")

#: Keys of the Comfort screen (bound there; the plain mode's command word is the id).
COMFORT_KEYS: tuple[Key, ...] = (
    Key(
        "calibrate",
        "g",
        "guided_calibration",
        N_("Comfort screen: guided calibration of threshold and comfort maximum (clinician PIN)"),
        N_("G"),
        "comfort",
    ),
)

#: Keys of the guided calibration (bound on its screen, where they come before Reading's N).
CALIBRATION_KEYS: tuple[Key, ...] = (
    Key(
        "yes",
        "y",
        "answer(True)",
        N_("Calibration: yes, I feel it, or yes, it is comfortable (also said: yes)"),
        N_("Y"),
        "calibration",
    ),
    Key(
        "no",
        "n",
        "answer(False)",
        N_("Calibration: no (also said: no)"),
        N_("N"),
        "calibration",
    ),
    Key(
        "cancel",
        "escape",
        "cancel_or_back",
        N_("Calibration: cancel the run (stimulation off, nothing stored), or go back"),
        N_("Escape"),
        "calibration",
    ),
)

#: Keys every control understands (documented and spoken with the rest; handled by the widgets).
CONTROL_KEYS: tuple[Key, ...] = (
    Key(
        "activate",
        "space,enter",
        "press",
        N_("Activate the focused control"),
        N_("Space or Enter"),
        "controls",
    ),
    Key(
        "adjust",
        "left,right",
        "adjust",
        N_("Change the focused setting's value"),
        N_("Left or Right arrow"),
        "controls",
    ),
    Key(
        "focus",
        "tab,down",
        "focus_next",
        N_("Next control (Shift Tab or Up: previous)"),
        N_("Tab or Down arrow"),
        "controls",
    ),
)

BOUND_KEYS: tuple[Key, ...] = GLOBAL_KEYS + READING_KEYS + LEVEL_KEYS  # the app's bindings
SCREEN_KEYS: tuple[Key, ...] = COMFORT_KEYS + CALIBRATION_KEYS  # bound on their own screens
ALL_KEYS: tuple[Key, ...] = BOUND_KEYS + SCREEN_KEYS + CONTROL_KEYS


def bindings(keys: tuple[Key, ...]) -> list[BindingType]:
    return [k.binding() for k in keys]


def help_lines() -> list[str]:
    """One line per key, as shown and spoken by F1."""
    lines = []
    for k in ALL_KEYS:
        if not k.group:
            lines.append(f"{_(k.spoken)}: {_(k.description)}")
        elif k is LEVEL_KEYS[0]:
            lines.append(_(LEVEL_HELP))
    return lines


def spoken_help() -> str:
    said = _("Keys.") + " " + ". ".join(help_lines()) + "."
    if current_language() != "en":  # the recogniser knows only US English
        said += " " + _(VOICE_COMMANDS_NOTICE)
    return said
