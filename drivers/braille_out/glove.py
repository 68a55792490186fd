"""The electrotactile glove as a braille output: one cell at a time through the glove driver."""

from __future__ import annotations

import logging
from collections.abc import Sequence

from drivers.braille_out.base import BrailleOutput
from drivers.bus import I2CBus, available_buses, open_bus
from drivers.cells import Cell, check_cell
from drivers.glove.client import GloveClient, ServiceAddress, connect_glove
from drivers.glove.driver import GloveDriver
from drivers.glove.settings import StimulationSettings
from drivers.glove.simulator import GloveSimulator

log = logging.getLogger(__name__)

# The glove as the app holds it: through the glove service (the app), or in-process (tests).
GloveHandle = GloveDriver | GloveClient


class GloveBraille(BrailleOutput):
    """Present cells on the glove. The glove shows one cell at a time (``cells_at_once``)."""

    name = "glove"
    description = "electrotactile glove, one braille cell at a time"
    cells_at_once = 1

    def __init__(
        self,
        driver: GloveHandle,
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
        cls,
        bus_number: int | None = None,
        settings: StimulationSettings | None = None,
        *,
        service: ServiceAddress | None = None,
        user: str | None = None,
        intensity_ma: float | None = None,
        calibration: bool = False,
    ) -> GloveBraille:
        """The glove on an I2C bus, or the board simulator when ``bus_number`` is None.

        With ``service`` (what the app does), through the glove service, which clamps
        ``settings`` to ``user``'s limits (None: the device's default ceiling); without it the
        driver runs in this process (tests of the driver itself).
        """
        if service is not None:
            client = connect_glove(
                service,
                bus_number,
                user=user,
                settings=settings,
                intensity_ma=intensity_ma,
                calibration=calibration,
            )
            return cls(client)
        bus = GloveSimulator() if bus_number is None else open_bus(bus_number)
        try:
            driver = GloveDriver(bus, settings).open()
            if intensity_ma is not None:
                driver.set_intensity(intensity_ma)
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
        if isinstance(self.driver, GloveClient) and self._owns:
            self._close_client(self.driver)
            return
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

    @staticmethod
    def _close_client(client: GloveClient) -> None:
        if client.simulated:
            try:
                gap_us = client.board()["max_heartbeat_gap_us"]
            except Exception:  # the service may be gone: closing must still work
                log.debug("no heartbeat figure from the glove service", exc_info=True)
            else:
                log.info("simulated glove: longest heartbeat gap while armed %.1f ms", gap_us / 1e3)
        client.close()
