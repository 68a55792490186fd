"""Per-electrode gains, measured on the simulator's electrode trace (what flowed)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pytest

from drivers.glove import GloveDriver, GloveSimulator, ManualClock, StimulationSettings, safety
from drivers.glove import registers as R
from drivers.glove.physics import ElectrodeLoad
from drivers.glove.settings import SettingsError
from drivers.glove.simulator import _default_loads
from drivers.glove.trace import render_trace
from tests.fakes.i2c import RecordingBus
from tests.unit.drivers.glove.trace_checks import DENSE_HZ, electrode_peak_ma, plateaus

GAINS = (1.0, 0.5, 0.25, 0.75, 0.0, 0.6)
PULSE_S = 280e-6  # one electrode's pulse at the default 100 us phase width


def open_glove(
    gains: Sequence[float] | None, intensity_ma: float = 4.0, firmware_minor: int = 3
) -> tuple[GloveDriver, GloveSimulator, ManualClock, RecordingBus]:
    clock = ManualClock()
    sim = GloveSimulator(clock, sweat_drop=0.0, firmware_minor=firmware_minor)
    bus = RecordingBus(sim)
    settings = StimulationSettings(
        profile_intensity_ma=intensity_ma,
        clinician_ceiling_ma=6.0,
        electrode_gains=None if gains is None else tuple(gains),
    )
    driver = GloveDriver(bus, settings, clock=clock, background=False)
    driver.open()
    return driver, sim, clock, bus


def median_ma(points: list[tuple[float, float]]) -> float:
    return float(np.median([ma for _t, ma in points]))


def test_each_electrode_carries_the_intensity_times_its_gain() -> None:
    t_before = ManualClock().now()
    driver, sim, clock, _bus = open_glove(GAINS)
    driver.wait(1.2)  # the soft start ramps to 4 mA in 1 s
    t0 = clock.now()
    driver.present_cell(0x3F, 0.5)
    driver.wait(0.6)
    t1 = clock.now()
    for e, gain in enumerate(GAINS):
        if gain:
            assert median_ma(plateaus(sim, t0, t1, e)) == pytest.approx(4.0 * gain, rel=0.03)
    peaks = electrode_peak_ma(sim, t_before, t1)
    for e, gain in enumerate(GAINS):
        assert peaks[e] <= 4.0 * gain + 1e-9, f"electrode {e}: {peaks[e]} mA"
    # The gain-0 electrode: no current and no voltage at any time, from before open to the end.
    trace = render_trace(sim, t_before, t1, DENSE_HZ, electrodes=[4])
    assert not np.any(trace.current_ma) and not np.any(trace.voltage_v)
    assert peaks[0] > 3.9 and peaks[5] > 0.6 * 3.9  # while the others do carry current
    driver.close()


def test_a_gain_of_zero_is_never_probed() -> None:
    driver, sim, clock, _bus = open_glove(GAINS)
    t0 = clock.now()
    found = driver.measure_impedances()
    assert found[4] is None and all(z is not None for e, z in enumerate(found) if e != 4)
    trace = render_trace(sim, t0, clock.now(), DENSE_HZ)
    active = {e for e in trace.electrodes if np.any(trace.current_of(e))}
    assert active == {0, 1, 2, 3, 5}
    # The probe is a sensing pulse: held at 0.25 mA, or the electrode's own bound if lower.
    peaks = electrode_peak_ma(sim, t0, clock.now())
    assert all(peaks[e] <= min(0.25, 4.0 * g) + 1e-9 for e, g in enumerate(GAINS))
    assert peaks[0] > 0.2
    driver.close()


def test_gains_changed_mid_cell_ramp_up_and_hold_down_at_once() -> None:
    driver, sim, clock, _bus = open_glove((0.25, 1.0, 1.0, 1.0, 1.0, 1.0))
    driver.present_cell(0b11)  # dots 1 and 2: electrodes 0 and 1, until the next cell
    driver.wait(1.5)
    t_change = clock.now()
    driver.set_electrode_gains((1.0, 0.25, 1.0, 1.0, 1.0, 1.0))
    driver.wait(1.5)
    t1 = clock.now()
    before0 = plateaus(sim, t_change - 0.3, t_change, 0)
    assert median_ma(before0) == pytest.approx(1.0, rel=0.03)
    # Electrode 0 (raised 0.25 -> 1): ramps, no 100 ms window adds more than 0.5 mA.
    rising = plateaus(sim, t_change - 0.1, t1, 0)
    times = np.array([t for t, _ma in rising])
    amps = np.array([ma for _t, ma in rising])
    dt = times[None, :] - times[:, None]
    rise = amps[None, :] - amps[:, None]
    window = (dt > 0) & (dt <= 0.1)
    assert rise[window].max() <= 0.5 + 0.03, "more than 0.5 mA per 100 ms"
    assert rise[window].max() > 0.3  # and it did ramp, not wait
    assert amps[-1] == pytest.approx(4.0, rel=0.03)
    assert electrode_peak_ma(sim, t_change, t1)[0] <= 4.0 + 1e-9
    # Electrode 1 (lowered 1 -> 0.25): held at 1 mA from the pulse after the change.
    assert median_ma(plateaus(sim, t_change - 0.3, t_change, 1)) == pytest.approx(4.0, rel=0.03)
    after = electrode_peak_ma(sim, t_change + 2 * PULSE_S, t1)[1]
    assert after <= 1.0 + 1e-9
    assert median_ma(plateaus(sim, t_change + 0.1, t1, 1)) == pytest.approx(1.0, rel=0.03)
    assert driver.fault is None
    driver.close()


def test_no_pulse_exceeds_the_ramped_level_when_an_impedance_is_learnt() -> None:
    # Issue 3's gap: a pulse to learn an unknown impedance went out at the 5 V minimum whatever
    # the ramp (0.83 mA into this 6 kOhm electrode). Now the board holds it at the ramped level.
    clock = ManualClock()
    loads = _default_loads(6, seed=1)
    loads[1] = ElectrodeLoad(6_000.0, loads[1].capacitance_f)
    sim = GloveSimulator(clock, sweat_drop=0.0, loads=loads)
    bus = RecordingBus(sim)
    settings = StimulationSettings(profile_intensity_ma=4.0, electrode_gains=(1, 0, 1, 1, 1, 1))
    driver = GloveDriver(bus, settings, clock=clock, background=False).open()
    assert driver.impedances_ohm()[1] == safety.PROBE_IMPEDANCE_OHM  # gain 0: never probed
    driver.present_cell(0b11)  # electrodes 0 and 1
    driver.wait(1.2)
    t_change = clock.now()
    driver.set_electrode_gains((1.0,) * 6)  # electrode 1 now ramps from 0, impedance unknown
    driver.wait(1.3)  # 4 mA at 4 mA/s, and a burst more
    pulses = plateaus(sim, t_change, clock.now(), 1)
    assert pulses, "the raised electrode must pulse"
    for start, ma in pulses:
        ramped = min(4.0, 4.0 * (start - t_change))  # 4 mA/s from the change
        assert ma <= ramped + 1e-9, f"{start - t_change:.3f} s: {ma} mA > {ramped} mA"
    first_start, first_ma = pulses[0]
    assert first_ma < 0.8 * 5.0 / 6.0  # it was held: 5 V alone would drive 0.83 mA
    peaks = electrode_peak_ma(sim, t_change, first_start + 0.02)  # edges included
    assert peaks[1] <= 4.0 * (first_start + 0.02 - t_change) + 1e-9
    assert pulses[-1][1] == pytest.approx(4.0, rel=0.03) and driver.fault is None
    driver.close()


def test_older_firmware_applies_the_gains_through_the_amplitudes() -> None:
    driver, sim, clock, bus = open_glove(GAINS, firmware_minor=2)
    driver.wait(1.2)
    t0 = clock.now()
    driver.present_cell(0x3F, 0.5)
    driver.wait(0.6)
    for e, gain in enumerate(GAINS):
        got = plateaus(sim, t0, clock.now(), e)
        if gain:
            assert median_ma(got) == pytest.approx(4.0 * gain, rel=0.03)
        else:
            assert not got
    limits = range(R.ELECTRODE_LIMIT_UA.address, R.ELECTRODE_LIMIT_UA.address + 16)
    assert not [t for t in bus.transfers if t.register in limits]  # never NACKed
    assert driver.fault is None
    driver.close()


def test_gains_are_validated() -> None:
    with pytest.raises(SettingsError, match="6 or 8 values"):
        StimulationSettings(electrode_gains=(1.0,) * 5)
    with pytest.raises(SettingsError, match=r"electrode 3 gain 1\.2 is outside 0-1"):
        StimulationSettings(electrode_gains=(1.0, 1.0, 1.2, 1.0, 1.0, 1.0))
    with pytest.raises(SettingsError, match="electrode 1 gain must be a number"):
        StimulationSettings(electrode_gains=(math.nan,) + (1.0,) * 5)
    s = StimulationSettings(profile_intensity_ma=3.0, electrode_gains=[1, 0.5, 0, 1, 1, 1])  # type: ignore[arg-type]
    assert s.electrode_gains == (1.0, 0.5, 0.0, 1.0, 1.0, 1.0)
    assert s.electrode_limit_ma(1, 6) == pytest.approx(1.5)
    clock = ManualClock()
    eight = StimulationSettings(electrode_gains=(1.0,) * 8)
    with pytest.raises(SettingsError, match="8 electrode gains for a glove with 6 electrodes"):
        GloveDriver(GloveSimulator(clock), eight, clock=clock, background=False).open()


def test_a_wrong_gain_change_is_refused_and_changes_nothing() -> None:
    driver, _sim, _clock, _bus = open_glove(GAINS)
    with pytest.raises(SettingsError):
        driver.set_electrode_gains((1.0,) * 8)
    with pytest.raises(SettingsError):
        driver.set_electrode_gains((1.0, 1.0, 1.0, 1.0, 1.0, -0.1))
    assert driver.electrode_gains == GAINS
    driver.close()
