"""The electrotactile glove as a braille output: one cell at a time through the glove driver."""

from __future__ import annotations

import logging
from collections.abc import Sequence

from drivers.braille_out.base import BrailleOutput
from drivers.bus import I2CBus, available_buses, open_bus
from drivers.cells import Cell, check_cell
from drivers.glove.driver import GloveDriver
from drivers.glove.settings import StimulationSettings
from drivers.glove.simulator import GloveSimulator

log = logging.getLogger(__name__)


class GloveBraille(BrailleOutput):
    """Present cells on the glove. The glove shows one cell at a time (``cells_at_once``)."""

    name = "glove"
    description = "electrotactile glove, one braille cell at a time"
    cells_at_once = 1

    def __init__(
        self,
        driver: GloveDriver,
        cell_s: float = 0.5,
        owns_driver: bool = True,
        bus: I2CBus | None = None,
    ) -> None:
        self.driver = driver
        self.cell_s = cell_s
        self._owns = owns_driver
        self._bus = bus  # closed with the output when this output opened it

    @classmethod
    def check(cls) -> bool:
        """A real glove needs an I2C bus; no side effects (the simulator needs nothing)."""
        return bool(available_buses())

    @classmethod
    def open(
        cls, bus_number: int | None = None, settings: StimulationSettings | None = None
    ) -> GloveBraille:
        """The glove on an I2C bus, or the board simulator when ``bus_number`` is None."""
        bus = GloveSimulator() if bus_number is None else open_bus(bus_number)
        try:
            driver = GloveDriver(bus, settings).open()
        except BaseException:
            bus.close()  # e.g. settings the glove cannot take: nothing was started
            raise
        return cls(driver, bus=bus)

    def show(self, cells: Sequence[Cell], text: str | None = None) -> None:
        """One cell: stimulate it until the next call. Several: one after another, blocking."""
        cells = [check_cell(c) for c in cells]
        if not cells:
            self.driver.blank()
        elif len(cells) == 1:
            self.driver.present_cell(cells[0])
        else:
            self.driver.present_cells(cells, self.cell_s)

    def clear(self) -> None:
        self.driver.blank()

    def emergency_stop(self, source: str = "braille output") -> None:
        self.driver.emergency_stop(source)

    def close(self) -> None:
        try:
            if self._owns:
                self.driver.close()
            else:
                self.driver.blank()
        finally:
            if self._bus is not None:
                if isinstance(self._bus, GloveSimulator):
                    # the margin left to the board's 100 ms watchdog on this machine
                    log.info(
                        "simulated glove: longest heartbeat gap while armed %.1f ms",
                        self._bus.max_heartbeat_gap_us / 1000,
                    )
                self._bus.close()
                self._bus = None
