"""The glove as calibration's and the recognition test's :class:`Stimulator`.

Everything goes through the glove driver, so every one of its safety limits applies: the current
asked for is clamped to the driver's ceilings (the clinician's ceiling for the run among them),
changes are ramped, faults latch the output off. At the end the glove is left at zero.
"""

from __future__ import annotations

import dataclasses

from drivers.braille_out.glove import GloveBraille, GloveHandle
from drivers.glove.client import ServiceAddress
from drivers.glove.driver import HEARTBEAT_S
from drivers.glove.errors import StimulationStopped
from drivers.glove.settings import MAX_RAMP_MA_PER_S, StimulationSettings


def calibration_settings(
    ceiling_ma: float, phase_width_us: int | None = None, pulse_rate_hz: float | None = None
) -> StimulationSettings:
    """Driver settings whose every intensity limit is the run's ceiling (and no higher).

    A threshold depends on the waveform, so a user's own phase width and pulse rate (from their
    profile) are used where known: the limits found are then the ones they read with.
    """
    stim = StimulationSettings(profile_intensity_ma=ceiling_ma, clinician_ceiling_ma=ceiling_ma)
    if phase_width_us is not None:
        stim = dataclasses.replace(stim, phase_width_us=int(phase_width_us))
    if pulse_rate_hz is not None:
        # As for reading (app/reading/presenter_backend.py): a slow rate gets fewer pulses per burst
        # so that a burst still fits in its period.
        rate_hz = max(1, round(pulse_rate_hz))
        pulses = max(1, min(stim.burst_pulses, rate_hz // stim.burst_rate_hz))
        stim = dataclasses.replace(stim, pulse_rate_hz=rate_hz, burst_pulses=pulses)
    return stim


class DriverStimulator:
    """Set the current and present cells through a glove driver another part owns (the TUI's
    reading backend); satisfies ``Stimulator``. It never closes the driver."""

    def __init__(self, driver: GloveHandle) -> None:
        self.driver = driver

    def set_intensity_ma(self, intensity_ma: float, electrode: int | None = None) -> None:
        # The driver's current is one for all electrodes; a per-electrode run presents only that
        # electrode's dot, so the current set here is the one it gets.
        target_ma = self.driver.set_intensity(intensity_ma, "calibration")
        if target_ma > 0:
            self._settle(target_ma)

    def _settle(self, target_ma: float) -> None:
        """Wait, dots blank (nothing flows), until the driver's ramp is at ``target_ma``.

        The driver ramps every change (down as well as up) at MAX_RAMP_MA_PER_S; without this
        wait a stimulus after a step down would start at the stronger level before it (measured:
        a first 0.2 mA stimulus after reading at 3.8 mA flowed at 3 mA), and the answer would be
        about a current nobody asked for.
        """
        gap_ma = abs(self.driver.level_ma - target_ma)
        if gap_ma < 1e-6:
            return
        self.driver.blank()
        waited_s, most_s = 0.0, gap_ma / MAX_RAMP_MA_PER_S + 5 * HEARTBEAT_S
        while abs(self.driver.level_ma - target_ma) >= 1e-6 and waited_s < most_s:
            if self.driver.wait(HEARTBEAT_S):
                raise StimulationStopped(f"stimulation stopped: {self.driver.fault}")
            waited_s += HEARTBEAT_S

    def present_cell(self, cell: int, duration_s: float) -> None:
        if cell:
            self.driver.present_cell(cell, duration_s)
        else:
            self.driver.blank()
        stopped = self.driver.wait(duration_s)
        self.driver.blank()
        if stopped:
            raise StimulationStopped(f"stimulation stopped: {self.driver.fault}")

    def stop(self) -> None:
        """Zero the current and the dots now; the glove stays open for another run."""
        self.driver.set_intensity(0.0, "stop")
        self.driver.blank()


class GloveStimulator(DriverStimulator):
    """The glove opened for one run (calibration, recognition): closed, at zero, at the end."""

    def __init__(self, output: GloveBraille) -> None:
        super().__init__(output.driver)
        self.output = output
        self._closed = False

    @classmethod
    def open(
        cls,
        ceiling_ma: float,
        bus_number: int | None = None,
        phase_width_us: int | None = None,
        pulse_rate_hz: float | None = None,
        *,
        service: ServiceAddress | None = None,
        user: str | None = None,
    ) -> GloveStimulator:
        """The glove on I2C bus ``bus_number``, or the board simulator when None; through the
        glove service when ``service`` is given, which holds the run under ``user``'s clinician
        ceiling whatever ``ceiling_ma`` asks."""
        settings = calibration_settings(ceiling_ma, phase_width_us, pulse_rate_hz)
        return cls(
            GloveBraille.open(bus_number, settings, service=service, user=user, calibration=True)
        )

    def close(self) -> None:
        """Leave every output at zero and release the glove (and its bus)."""
        if self._closed:
            return
        self._closed = True
        try:
            self.stop()
        except StimulationStopped:
            pass  # latched off already: nothing flows
        finally:
            self.output.close()
