"""The driver on the simulated board: what flowed on the electrodes, and the events it sent."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from drivers.cells import EIGHT_ELECTRODES, cell_from_dots
from drivers.glove import (
    CellPresented,
    EmergencyStop,
    FaultEvent,
    FaultKind,
    GloveDriver,
    GloveSimulator,
    IntensityChanged,
    Rearmed,
    StimulationSettings,
    StimulationStopped,
    TelemetrySecond,
)
from drivers.glove import registers as R
from drivers.glove.link import BoardLink
from drivers.glove.physics import ElectrodeLoad
from drivers.glove.trace import render_trace
from tests.unit.drivers.glove.conftest import Rig
from tests.unit.drivers.glove.trace_checks import last_activity_s, max_abs, pulse_charges

PULSE_S = 280e-6  # one electrode's pulse at the default 100 us phase width


def plateaus_ma(sim: GloveSimulator, t0: float, t1: float, electrode: int) -> list[float]:
    return [r.wave.sense_a * 1000 for r in sim.pulse_records(t0, t1) if r.electrode == electrode]


def test_a_cell_drives_exactly_its_electrodes_at_the_intensity(rig: Rig) -> None:
    rig.driver.wait(0.6)  # the soft start ramps to the 2 mA default
    cell = cell_from_dots([1, 2, 5])
    t0 = rig.clock.now()
    rig.driver.present_cell(cell, 0.3)
    rig.driver.wait(0.4)
    trace = render_trace(rig.sim, t0, rig.clock.now(), 1_000_000)
    active = {e for e in trace.electrodes if np.any(trace.current_of(e))}
    assert active == {0, 1, 4}
    for e in active:
        assert np.median(plateaus_ma(rig.sim, t0, rig.clock.now(), e)) == pytest.approx(
            2.0, rel=0.03
        )
    # The cell ended after its 0.3 s: nothing flows in the last 60 ms.
    assert last_activity_s(rig.sim, t0 + 0.34, rig.clock.now()) is None
    shown = rig.of(CellPresented)
    assert [(e.cell, e.electrode_mask) for e in shown] == [(cell, 0b10011)]


def test_eight_electrode_glove_uses_its_map() -> None:
    r = Rig(electrodes=8).open()
    r.driver.wait(0.5)
    t0 = r.clock.now()
    r.driver.present_cell(cell_from_dots([4, 7]))
    r.driver.wait(0.2)
    recs = r.sim.pulse_records(t0, r.clock.now())
    assert {x.electrode for x in recs} == {
        EIGHT_ELECTRODES.electrode_for_dot[3],
        EIGHT_ELECTRODES.electrode_for_dot[6],
    }
    r.driver.close()


def test_intensity_is_clamped_to_the_smallest_limit() -> None:
    settings = StimulationSettings(
        profile_intensity_ma=4.0, clinician_ceiling_ma=3.0, phase_width_us=400
    )
    r = Rig(settings).open()
    assert r.driver.limit_ma == pytest.approx(3.0)
    assert r.driver.set_intensity(20.0) == pytest.approx(3.0)
    change = r.of(IntensityChanged)[-1]
    assert (change.requested_ma, change.target_ma) == (20.0, pytest.approx(3.0))
    t0 = r.clock.now()
    r.driver.present_cell(0x3F)
    r.driver.wait(1.0)
    max_ma, max_v = max_abs(r.sim, t0, r.clock.now())
    assert 2.9 < max_ma <= 3.0 and max_v <= 300.0
    r.driver.close()


def test_charge_per_phase_and_density_limit_the_current() -> None:
    s = StimulationSettings(
        profile_intensity_ma=8,
        clinician_ceiling_ma=9,
        phase_width_us=500,
        charge_per_phase_limit_uc=1.5,
    )
    assert s.max_current_ma == pytest.approx(3.0)  # 1.5 uC / 500 us
    s = StimulationSettings(
        profile_intensity_ma=8,
        clinician_ceiling_ma=9,
        electrode_area_mm2=1.0,
        current_density_limit_ma_per_mm2=2.5,
    )
    assert s.max_current_ma == pytest.approx(2.5)


def test_intensity_changes_ramp_on_the_electrodes() -> None:
    r = Rig(StimulationSettings(profile_intensity_ma=5.0)).open()
    r.driver.set_intensity(1.0)
    r.driver.present_cell(0b1)
    r.driver.wait(0.5)
    t0 = r.clock.now()
    r.driver.set_intensity(4.0)
    r.driver.wait(1.2)
    recs = [x for x in r.sim.pulse_records(t0 - 0.1, r.clock.now()) if x.electrode == 0]
    times = np.array([x.start_us / 1e6 for x in recs])
    amps = np.array([x.wave.sense_a * 1000 for x in recs])
    # No 100 ms window saw more than 0.5 mA added (plus 0.03 mA of regulation error).
    dt = times[None, :] - times[:, None]
    rise = amps[None, :] - amps[:, None]
    window = (dt > 0) & (dt <= 0.1)
    assert rise[window].max() <= 0.5 + 0.03, "more than 0.5 mA per 100 ms"
    assert rise[window].max() > 0.3  # and it did ramp
    assert amps[-1] == pytest.approx(4.0, rel=0.03)
    r.driver.close()


def test_current_is_regulated_when_skin_impedance_changes() -> None:
    rig = Rig(StimulationSettings(profile_intensity_ma=5.0)).open()
    rig.driver.set_intensity(2.0)
    rig.driver.present_cell(0b11)
    rig.driver.wait(0.5)
    old = rig.sim.loads[0]
    rig.sim.loads[0] = ElectrodeLoad(old.resistance_ohm * 0.7, old.capacitance_f)  # sweat
    t_change = rig.clock.now()
    rig.driver.wait(0.5)
    after = plateaus_ma(rig.sim, t_change + 0.1, rig.clock.now(), 0)
    assert np.median(after) == pytest.approx(2.0, rel=0.03)
    assert rig.driver.fault is None


def test_levels_and_steps(rig: Rig) -> None:
    assert rig.driver.set_level(5) == pytest.approx(1.0)  # half of the 2 mA limit
    assert rig.driver.stronger() == pytest.approx(1.5)
    assert rig.driver.stronger(2.0) == pytest.approx(2.0)  # clamped
    assert rig.driver.weaker(0.25) == pytest.approx(1.75)
    with pytest.raises(ValueError):
        rig.driver.set_level(11)
    assert [e.reason for e in rig.of(IntensityChanged)] == [
        "level",
        "stronger",
        "stronger",
        "weaker",
    ]


def test_fault_latches_until_rearm_and_rearm_soft_starts(rig: Rig) -> None:
    rig.driver.present_cell(0b1)
    rig.driver.wait(0.5)
    rig.sim.inject("short", rig.clock.now(), electrode=0)
    rig.driver.wait(0.2)
    fault = rig.driver.fault
    assert isinstance(fault, FaultEvent) and fault.kind is FaultKind.SHORT
    assert fault.electrode == 0
    with pytest.raises(StimulationStopped, match="short"):
        rig.driver.present_cell(0b1)
    rig.sim.inject("recover", rig.clock.now())
    rig.driver.rearm()
    assert rig.driver.fault is None and rig.driver.level_ma == 0.0
    t0 = rig.clock.now()
    rig.driver.present_cell(0b1)
    rig.driver.wait(0.6)
    amps = plateaus_ma(rig.sim, t0, rig.clock.now(), 0)
    assert amps[0] < 0.5 < 1.9 < amps[-1]
    assert len(rig.of(Rearmed)) == 1


def test_missed_heartbeat_zeroes_the_output(rig: Rig) -> None:
    rig.driver.present_cell(0x3F)
    rig.driver.wait(0.3)
    last_beat = rig.clock.now()
    rig.clock.advance(0.25)  # the driver's thread stalls: no heartbeat
    rig.driver.service()
    fault = rig.driver.fault
    assert isinstance(fault, FaultEvent) and fault.kind is FaultKind.WATCHDOG
    assert last_activity_s(rig.sim, last_beat + 0.1 + PULSE_S, rig.clock.now()) is None


def test_implausible_sensor_stops_stimulation(rig: Rig) -> None:
    rig.driver.present_cell(0b1)
    rig.driver.wait(0.3)
    rig.sim.inject("sensor", rig.clock.now())
    t = rig.clock.now()
    rig.driver.wait(0.2)
    fault = rig.driver.fault
    assert isinstance(fault, FaultEvent) and fault.kind is FaultKind.IMPLAUSIBLE
    assert last_activity_s(rig.sim, fault.t_s + PULSE_S, rig.clock.now()) is None
    assert fault.t_s - t < 0.1


def test_emergency_stop_from_another_thread_on_real_time() -> None:
    sim = GloveSimulator()
    driver = GloveDriver(sim).open()
    stops: list[EmergencyStop] = []
    driver.add_listener(lambda e: stops.append(e) if isinstance(e, EmergencyStop) else None)
    try:
        driver.present_cell(0x3F)
        time.sleep(0.3)
        done = threading.Event()
        returned: list[float] = []

        def voice() -> None:
            driver.emergency_stop("voice")
            returned.append(time.monotonic())
            done.set()

        threading.Thread(target=voice).start()
        assert done.wait(2.0)
        time.sleep(0.1)
        assert last_activity_s(sim, returned[0] + PULSE_S, time.monotonic()) is None
        assert BoardLink(sim).read_value(R.ARM) == 0
        with pytest.raises(StimulationStopped, match="emergency stop"):
            driver.present_cell(0x01)
    finally:
        driver.close()
    assert [s.source for s in stops] == ["voice"]


def test_close_leaves_outputs_at_zero_after_an_exception() -> None:
    r = Rig()
    with pytest.raises(RuntimeError), r.driver:
        r.driver.present_cell(0x3F)
        r.driver.wait(0.3)
        raise RuntimeError("the presenter crashed")
    closed = r.clock.now()
    r.clock.advance(0.5)
    assert BoardLink(r.sim).read_value(R.ARM) == 0
    assert last_activity_s(r.sim, closed + PULSE_S, r.clock.now()) is None


def test_close_on_a_dead_bus_relies_on_the_watchdog() -> None:
    r = Rig().open()
    r.driver.present_cell(0x3F)
    r.driver.wait(0.3)
    last_beat = r.clock.now()
    r.sim.inject("i2c", last_beat + 0.001, duration_s=10.0)  # the bus dies
    r.clock.advance(0.002)
    r.driver.close()  # cannot disarm; must not raise either
    r.clock.advance(0.5)
    assert last_activity_s(r.sim, last_beat + 0.1 + PULSE_S, r.clock.now()) is None


def test_telemetry_every_second_per_electrode(rig: Rig) -> None:
    rig.driver.present_cell(0b101)
    rig.driver.wait(3.0)
    seconds = rig.of(TelemetrySecond)
    assert len(seconds) >= 2
    full = seconds[-1]
    assert [row.electrode for row in full.electrodes] == [0, 2]
    for row in full.electrodes:
        load = rig.sim.loads[row.electrode]
        assert row.pulses == 90  # 6 pulses x 15 bursts
        assert row.mean_current_ma == pytest.approx(2.0, rel=0.03)
        assert 2.0 <= row.max_current_ma <= 2.0 + 1e-6  # edges reach the clamp, never more
        assert row.impedance_kohm == pytest.approx(load.resistance_ohm / 1000, rel=0.03)
        assert row.mean_voltage_v == pytest.approx(2.0 * load.resistance_ohm / 1000, rel=0.03)


def test_a_broken_listener_does_not_stop_the_glove(rig: Rig) -> None:
    def broken(_event: object) -> None:
        raise RuntimeError("listener bug")

    rig.driver.add_listener(broken)
    rig.driver.present_cell(0b1)
    rig.driver.wait(0.2)
    assert rig.driver.fault is None and rig.of(CellPresented)


def test_lowering_the_ceiling_takes_effect_at_once(rig: Rig) -> None:
    rig.driver.present_cell(0x3F)
    rig.driver.wait(0.6)
    rig.driver.update_settings(
        StimulationSettings(profile_intensity_ma=2.0, clinician_ceiling_ma=1.0)
    )
    t = rig.clock.now()
    rig.driver.wait(0.3)
    max_ma, _ = max_abs(rig.sim, t + PULSE_S, rig.clock.now())
    assert max_ma <= 1.0
    assert rig.driver.target_ma == pytest.approx(1.0)


def test_lowering_the_ceiling_between_heartbeats_is_not_a_sensor_fault() -> None:
    r = Rig(StimulationSettings(profile_intensity_ma=3.0)).open()
    r.driver.present_cell(0x3F)
    r.driver.wait(1.0)
    r.clock.advance(0.07)  # a whole burst at 3 mA since the last heartbeat
    r.driver.update_settings(StimulationSettings(profile_intensity_ma=1.0))
    r.driver.wait(0.3)
    assert r.driver.fault is None
    t = r.clock.now()
    r.driver.wait(0.3)
    assert max_abs(r.sim, t, r.clock.now())[0] <= 1.0
    r.driver.close()


def test_pulses_are_charge_balanced(rig: Rig) -> None:
    t0 = rig.clock.now()
    rig.driver.present_cell(0x3F)
    rig.driver.wait(1.0)
    charges = pulse_charges(rig.sim, t0, rig.clock.now())
    assert len(charges) > 300
    for net, phase in charges:
        assert abs(net) <= 0.01 * phase
