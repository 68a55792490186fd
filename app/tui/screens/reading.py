"""The Reading screen: the word, its braille, a large dot diagram, and every reading setting."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.containers import Horizontal
from textual.widgets import Header, Static

from app.i18n import N_, _
from app.reading.backend import ReadingState
from app.reading.phrases import said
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


def said_mode_default() -> str:
    from app.reading.backend import ReadingMode

    return said(ReadingMode.BRAILLE)


class ReadingScreen(FingerEyeScreen):
    SCREEN_ID = "reading"
    TITLE_TEXT = N_("Reading")
    HINT = N_("P starts and pauses, F1 lists every key")

    def compose(self) -> ComposeResult:
        yield Header(show_clock=False, icon="")
        with Column(id="reading-body"):
            yield Static(_("Word: {word}").format(word=_("(loading the page)")), id="word")
            yield Static(_("Braille: {cells}").format(cells=""), id="braille")
            yield DotDiagram(_("(no cell)"), id="diagram")
            yield Static("", id="position")
            yield Static("", id="status")
            yield Static("", id="tracking")
            with Horizontal(id="transport"):
                yield ActionButton(_("Play"), id="play", hint=_("key {key}").format(key="P"))
                yield ActionButton(_("Repeat"), id="repeat", hint=_("key {key}").format(key="R"))
                yield ActionButton(_("Spell"), id="spell", hint=_("key {key}").format(key="S"))
                yield ActionButton(
                    _("Previous"), id="previous", hint=_("key {key}").format(key="B")
                )
                yield ActionButton(_("Next"), id="next", hint=_("key {key}").format(key="N"))
                yield ActionButton(
                    _("Next line"), id="next_line", hint=_("key {key}").format(key="L")
                )
            yield Setting(_("Mode"), said_mode_default(), cycles=True, id="mode")
            yield Setting(_("Speed"), _("{wpm} words per minute").format(wpm=60), id="speed")
            yield Setting(_("Intensity"), "0 mA", id="intensity")
            yield BrailleSetting(
                _("Braille"),
                _("grade {grade} {code}").format(grade=2, code="UEB"),
                id="braille-code",
            )
            yield ActionButton(_("Emergency stop"), id="emergency", hint=_("keys Control X or F12"))
        yield KeyHint()

    def on_mount(self) -> None:
        super().on_mount()
        self.show_state(self.fe_app.backend.state())

    def show_state(self, st: ReadingState) -> None:
        """Redraw every field from one snapshot."""
        word = st.word or (_("(loading the page)") if not st.loaded else _("(no word)"))
        self.query_one("#word", Static).update(_("Word: {word}").format(word=word))
        self.query_one("#braille", Static).update(
            _("Braille: {cells}").format(cells=to_unicode(st.cells))
        )
        self.query_one("#diagram", DotDiagram).show_cells(st.cells)
        self.query_one("#position", Static).update(
            _("Position: {position}").format(position=st.position_label)
        )
        if not st.stimulation_on:
            status = _("STOPPED: stimulation off (P reads again)")
        elif st.playing:
            status = _("Reading")
        else:
            status = _("Paused") if st.loaded else _("Loading")
        if st.flowing_ma is not None and st.stimulation_on:
            status += _(", {value} mA measured on the glove").format(value=f"{st.flowing_ma:g}")
        if st.question == "comfort":
            status += _(". Comfort question: press 1 to 5 (5 is very comfortable)")
        self.query_one("#status", Static).update(_("Status: {status}").format(status=status))
        tracking = said(st.tracking) + (f" ({st.message})" if st.message else "")
        self.query_one("#tracking", Static).update(
            _("Tracking: {tracking}").format(tracking=tracking)
        )
        self.query_one("#play", ActionButton).label = _("Pause") if st.playing else _("Play")
        self.query_one("#mode", Setting).value = said(st.mode)
        self.query_one("#braille-code", Setting).value = _("grade {grade} {code}").format(
            grade=st.braille_grade, code=st.braille_code.upper()
        )
        self.query_one("#speed", Setting).value = _("{wpm} words per minute").format(
            wpm=st.speed_wpm
        )
        self.query_one("#intensity", Setting).value = (
            _("{value} mA of at most {limit} mA").format(
                value=f"{st.intensity_ma:g}", limit=f"{st.limit_ma:g}"
            )
            + f" {intensity_bar(st)}"
        )
