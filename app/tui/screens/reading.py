"""The Reading screen: the word, its braille, a large dot diagram, and every reading setting."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.containers import Horizontal
from textual.widgets import Header, Static

from app.reading.backend import ReadingState
from app.tui.screens.base import FingerEyeScreen
from app.tui.widgets.controls import ActionButton, BrailleSetting, Column, KeyHint, Setting
from app.tui.widgets.dot_diagram import DotDiagram
from drivers.cells import to_unicode


def intensity_bar(state: ReadingState, width: int = 20) -> str:
    """The intensity as a bar of # against the limit, so it reads without colour."""
    if state.limit_ma <= 0:
        return ""
    filled = round(width * state.intensity_ma / state.limit_ma)
    return "[" + "#" * filled + "." * (width - filled) + "]"


class ReadingScreen(FingerEyeScreen):
    SCREEN_ID = "reading"
    TITLE_TEXT = "Reading"
    HINT = "P starts and pauses, F1 lists every key"

    def compose(self) -> ComposeResult:
        yield Header(show_clock=False, icon="")
        with Column(id="reading-body"):
            yield Static("Word: (loading the page)", id="word")
            yield Static("Braille:", id="braille")
            yield DotDiagram("(no cell)", id="diagram")
            yield Static("", id="position")
            yield Static("", id="status")
            yield Static("", id="tracking")
            with Horizontal(id="transport"):
                yield ActionButton("Play", id="play", hint="key P")
                yield ActionButton("Repeat", id="repeat", hint="key R")
                yield ActionButton("Spell", id="spell", hint="key S")
                yield ActionButton("Previous", id="previous", hint="key B")
                yield ActionButton("Next", id="next", hint="key N")
                yield ActionButton("Next line", id="next_line", hint="key L")
            yield Setting("Mode", "braille", cycles=True, id="mode")
            yield Setting("Speed", "60 words per minute", id="speed")
            yield Setting("Intensity", "0 mA", id="intensity")
            yield BrailleSetting("Braille", "grade 2 UEB", id="braille-code")
            yield ActionButton("Emergency stop", id="emergency", hint="keys Control X or F12")
        yield KeyHint()

    def on_mount(self) -> None:
        super().on_mount()
        self.show_state(self.fe_app.backend.state())

    def show_state(self, st: ReadingState) -> None:
        """Redraw every field from one snapshot."""
        word = st.word or ("(loading the page)" if not st.loaded else "(no word)")
        self.query_one("#word", Static).update(f"Word: {word}")
        self.query_one("#braille", Static).update(f"Braille: {to_unicode(st.cells)}")
        self.query_one("#diagram", DotDiagram).show_cells(st.cells)
        self.query_one("#position", Static).update(f"Position: {st.position_label}")
        if not st.stimulation_on:
            status = "STOPPED: stimulation off (P reads again)"
        elif st.playing:
            status = "Reading"
        else:
            status = "Paused" if st.loaded else "Loading"
        if st.flowing_ma is not None and st.stimulation_on:
            status += f", {st.flowing_ma:g} mA measured on the glove"
        if st.question == "comfort":
            status += ". Comfort question: press 1 to 5 (5 is very comfortable)"
        self.query_one("#status", Static).update(f"Status: {status}")
        tracking = st.tracking.value + (f" ({st.message})" if st.message else "")
        self.query_one("#tracking", Static).update(f"Tracking: {tracking}")
        self.query_one("#play", ActionButton).label = "Pause" if st.playing else "Play"
        self.query_one("#mode", Setting).value = st.mode.value
        self.query_one(
            "#braille-code", Setting
        ).value = f"grade {st.braille_grade} {st.braille_code.upper()}"
        self.query_one("#speed", Setting).value = f"{st.speed_wpm} words per minute"
        self.query_one(
            "#intensity", Setting
        ).value = f"{st.intensity_ma:g} mA of at most {st.limit_ma:g} mA {intensity_bar(st)}"
