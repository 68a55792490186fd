"""The reader's outputs, opened in one place through the drivers' own priority selectors.

The glove (the board simulator, or the glove on an I2C bus) is the braille output the presenter
paces cell by cell; a refreshable display BRLTTY drives (BrlAPI, whenever brltty runs) mirrors
each whole word and steers reading with its keys; speech is the first of the speech drivers'
priority list that works (espeak-ng, speech-dispatcher, silence); the helper's HD44780 status
LCD is used when one answers on the glove's bus. Earcons go out through speech. The presenter
decides what each output gets (:mod:`app.presenter.core`); this module only finds and opens them.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from app.output import warn
from app.presenter.events import PresenterEvent, WordPresented
from app.reading.speech_log import LoggedSpeech
from drivers.braille_out.base import BrailleOutput, RecordingBraille
from drivers.braille_out.select import output_class
from drivers.cells import Cell
from drivers.errors import DriverError
from drivers.speech.base import NullSpeech, SpeechOutput
from drivers.speech.base import open_speech as open_speech_driver

if TYPE_CHECKING:
    from app.presenter.lcd_status import LcdStatusListener
    from drivers.braille_out.glove import GloveHandle

log = logging.getLogger(__name__)

KEY_POLL_S = 0.1


def open_speech(
    enabled: bool = True, log_path: Path | None = None, wav_dir: Path | None = None
) -> SpeechOutput:
    """The first speech output that works (espeak-ng, speech-dispatcher), else silence;
    optionally logged (``--speech-log``) and written as WAV files (``--speech-wav``)."""
    speech: SpeechOutput = NullSpeech()
    if enabled:
        try:
            speech = open_speech_driver()
        except DriverError as exc:
            # Said before the screen is taken; the app still runs (braille, or the user's own
            # screen reader) rather than refusing to start.
            warn(f"fingereye: no speech: {exc}")
    if wav_dir is not None:
        from app.reading.speech_wav import WavSpeech

        speech = WavSpeech(speech, wav_dir)
    return LoggedSpeech(speech, log_path) if log_path else speech


class TeeBraille(BrailleOutput):
    """The glove, and a recording of what it was given (the hidden ``--braille-log``)."""

    name = "tee"

    def __init__(self, first: BrailleOutput, second: BrailleOutput) -> None:
        self.first, self.second = first, second
        self.description = first.description
        self.cells_at_once = first.cells_at_once
        self.cell_count = first.cell_count

    @classmethod
    def check(cls) -> bool:
        return True

    def show(self, cells: Sequence[Cell], text: str | None = None) -> None:
        self.first.show(cells, text)  # the glove first: a refused cell is not recorded
        self.second.show(cells, text)

    def clear(self) -> None:
        self.first.clear()
        self.second.clear()

    def close(self) -> None:
        try:
            self.first.close()
        finally:
            self.second.close()


class DisplayMirror:
    """A refreshable display beside the glove: each presented word whole, its keys as commands.

    A presenter listener (words arrive on the presenter's thread); the keys are read in a
    thread of its own and handed to ``on_command`` (the presenter's command names).
    """

    def __init__(self, display: BrailleOutput) -> None:
        self.display = display
        self._stop = threading.Event()
        self._keys: threading.Thread | None = None
        self._broken = False

    def __call__(self, event: PresenterEvent) -> None:
        if isinstance(event, WordPresented) and not self._broken:
            try:
                self.display.show(event.cells, event.text)
            except Exception:  # a display unplugged mid-page: reading goes on without it
                log.exception("the braille display stopped taking cells")
                self._broken = True

    def start_keys(self, on_command: Callable[[str], None]) -> None:
        if self._keys is not None:
            return

        def read() -> None:
            while not self._stop.is_set():
                try:
                    name = self.display.read_command(timeout_s=KEY_POLL_S)
                except Exception:
                    log.exception("reading the braille display's keys failed")
                    return
                if name is not None and not self._stop.is_set():
                    try:
                        on_command(name)
                    except ValueError:
                        log.warning("braille display sent an unknown command %r", name)

        self._keys = threading.Thread(target=read, name="display-keys", daemon=True)
        self._keys.start()

    def close(self) -> None:
        self._stop.set()
        if self._keys is not None:
            self._keys.join(1.0)
        self.display.close()


def open_display() -> DisplayMirror | None:
    """The BrlAPI display when brltty runs (its ``check()``), else None; never raises."""
    cls = output_class("brlapi")
    if cls is None or not cls.check():
        return None
    try:
        return DisplayMirror(cls())
    except DriverError as exc:  # brltty runs but has no display for us: the glove is enough
        log.warning("braille display not used: %s", exc)
        return None


@dataclass
class Outputs:
    """Everything the reader perceives, opened together and closed together."""

    braille: BrailleOutput  # what the presenter paces cells on (the glove, maybe recorded)
    speech: SpeechOutput
    glove: BrailleOutput | None = None  # the GloveBraille behind ``braille``, when there is one
    display: DisplayMirror | None = None
    lcd: LcdStatusListener | None = None
    glove_name: str = "none"
    listeners: list[Callable[[PresenterEvent], None]] = field(default_factory=list)

    @property
    def driver(self) -> GloveHandle | None:
        """The glove's driver (in-process) or its service client, when the glove is open."""
        return getattr(self.glove, "driver", None)

    def close(self) -> None:
        try:
            if self.display is not None:
                self.display.close()
            self.speech.close()
        finally:
            self.braille.close()  # the glove: every electrode at zero, whatever happened


def open_lcd(bus: int | None, mode: str, reading_speed_wpm: int) -> LcdStatusListener | None:
    """The status LCD when one answers on I2C bus ``bus`` (the glove's), else None."""
    if bus is None:
        return None
    from app.presenter.lcd_status import LcdStatusListener
    from drivers.bus import open_bus
    from drivers.lcd.hd44780 import Hd44780
    from drivers.lcd.status import StatusLcd

    try:
        lcd = Hd44780(open_bus(bus))
    except (DriverError, OSError) as exc:
        log.info("no status LCD on bus %s: %s", bus, exc)
        return None
    return LcdStatusListener(StatusLcd(lcd), mode, reading_speed_wpm)


def open_outputs(
    glove: BrailleOutput,
    speech: SpeechOutput,
    *,
    braille_log: Path | None = None,
    bus: int | None = None,
    mode: str = "braille",
    reading_speed_wpm: int = 60,
    display: bool = True,
) -> Outputs:
    """The outputs around an open glove and speech: the BrlAPI display and the LCD when found,
    the braille log when asked for."""
    braille: BrailleOutput = glove
    if braille_log:
        braille = TeeBraille(glove, RecordingBraille(braille_log))
    mirror = open_display() if display else None
    lcd = open_lcd(bus, mode, reading_speed_wpm)
    listeners: list[Callable[[PresenterEvent], None]] = []
    if mirror is not None:
        listeners.append(mirror)
    if lcd is not None:
        listeners.append(lcd)
    name = "simulated" if bus is None else f"i2c-{bus}"
    return Outputs(braille, speech, glove, mirror, lcd, name, listeners)
