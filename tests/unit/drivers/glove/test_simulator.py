"""The board simulator as firmware: PEC, latching, watchdog, pulse train, physics, trace."""

from __future__ import annotations

import numpy as np
import pytest

from drivers.glove import GloveSimulator, ManualClock
from drivers.glove import registers as R
from drivers.glove.errors import GloveFault
from drivers.glove.link import BoardLink
from drivers.glove.physics import ElectrodeLoad, HvConverterModel, pulse_wave
from drivers.glove.trace import render_trace, write_trace_csv


def board(electrodes: int = 6) -> tuple[GloveSimulator, BoardLink, ManualClock]:
    clock = ManualClock()
    sim = GloveSimulator(clock, electrodes=electrodes, sweat_drop=0.0)
    return sim, BoardLink(sim), clock


def start_pulsing(link: BoardLink, mask: int, code_delta: int = 500, limit_ua: int = 5000) -> None:
    link.write(R.CURRENT_LIMIT_UA, limit_ua)
    codes = {e: (32768 + code_delta, 32768 - code_delta) for e in range(6) if mask >> e & 1}
    link.write_amplitudes(codes)
    link.write(R.ARM, R.ARM_KEY)
    link.write(R.DOT_MASK, mask)


def status(link: BoardLink) -> R.BoardStatus:
    return R.parse_status(link.read(R.STATUS))


def test_bad_pec_write_is_discarded_latches_crc_and_disarms() -> None:
    sim, link, _clock = board()
    start_pulsing(link, 0b1)
    sim.write_i2c_block_data(0x2A, R.DOT_MASK.address, [0x3F, 0x00])  # wrong PEC
    st = status(link)
    assert st.faults & R.FaultFlag.CRC and not st.status & R.Status.ARMED
    assert link.read_value(R.DOT_MASK) == 0b1  # the corrupted write did not land
    link.write(R.ARM, R.ARM_KEY)  # latched: arming is refused
    assert link.read_value(R.ARM) == 0
    link.write(R.FAULT_CLEAR, R.FAULT_CLEAR_KEY)
    link.write(R.ARM, R.ARM_KEY)
    assert link.read_value(R.ARM) == 1


def test_write_without_pec_is_a_crc_fault() -> None:
    sim, link, _clock = board()
    sim.write_byte_data(0x2A, R.ARM.address, R.ARM_KEY)
    assert status(link).faults & R.FaultFlag.CRC
    assert link.read_value(R.ARM) == 0


def test_out_of_range_settings_are_config_faults() -> None:
    _sim, link, _clock = board()
    link.write(R.PHASE_WIDTH_US, 55)  # not on the 10 us grid
    assert status(link).faults & R.FaultFlag.CONFIG
    link.write(R.FAULT_CLEAR, R.FAULT_CLEAR_KEY)
    link.write(R.CURRENT_LIMIT_UA, 10_001)  # above the op-amp's 10 mA
    assert status(link).faults & R.FaultFlag.CONFIG


def test_watchdog_expires_100_ms_after_the_last_heartbeat() -> None:
    sim, link, clock = board()
    start_pulsing(link, 0b11)
    armed_at = clock.now()
    clock.advance(0.06)
    link.write(R.HEARTBEAT, 1)
    clock.advance(0.099)
    assert status(link).status & R.Status.ARMED
    clock.advance(0.05)
    st = status(link)
    assert st.faults & R.FaultFlag.WATCHDOG
    assert sim.fault_time_s == pytest.approx(armed_at + 0.16, abs=1e-6)
    # Nothing flows after the pulse in progress at expiry.
    trace = render_trace(sim, armed_at + 0.16 + 0.00029, clock.now(), 1_000_000)
    assert not np.any(trace.current_ma) and not np.any(trace.voltage_v)


def test_the_longest_heartbeat_gap_while_armed_is_kept() -> None:
    sim, link, clock = board()
    clock.advance(0.5)  # disarmed: no heartbeat is due, so this is no gap
    start_pulsing(link, 0b1)
    for gap_s, value in ((0.02, 1), (0.07, 2), (0.03, 3)):
        clock.advance(gap_s)
        link.write(R.HEARTBEAT, value)
    clock.advance(0.05)
    link.write(R.HEARTBEAT, 3)  # the same value is no heartbeat
    assert sim.max_heartbeat_gap_us == pytest.approx(70_000, abs=50)
    assert status(link).status & R.Status.ARMED


def test_pulse_train_is_bursts_of_pulses_multiplexed_over_electrodes() -> None:
    sim, link, clock = board()
    start_pulsing(link, 0b101)
    t0 = clock.now()
    for _ in range(10):
        clock.advance(0.02)
        link.write(R.HEARTBEAT, int(clock.now() * 100) & 0xFF)
    recs = sim.pulse_records(t0, clock.now())
    starts = {e: [r.start_us for r in recs if r.electrode == e] for e in (0, 2)}
    assert not [r for r in recs if r.electrode not in (0, 2)]
    s0 = np.diff(starts[0])
    # 6 pulses 2860 us apart (350 Hz on the 10 us timer), bursts 66670 us apart (15 Hz).
    assert set(s0[:5]) == {2860}
    assert s0[5] == 66670 - 5 * 2860
    # Electrode 2 follows electrode 0 in each slot: 280 us later (2 x 100 + 40 + 40).
    assert starts[2][0] - starts[0][0] == 280
    trace = render_trace(sim, t0, clock.now(), 1_000_000)
    assert not np.any((trace.current_ma != 0).sum(axis=0) > 1), "two electrodes at once"


def test_dot_mask_write_starts_a_burst_within_50_us() -> None:
    sim, link, clock = board()
    start_pulsing(link, 0)
    clock.advance(0.01)
    t = clock.now()
    link.write(R.DOT_MASK, 0b1)
    clock.advance(0.001)
    first = sim.pulse_records(t, clock.now())[0]
    assert 0 <= first.start_us / 1e6 - t <= 50e-6


def test_converter_model_has_gain_offset_and_rails() -> None:
    hv = HvConverterModel()
    assert hv.output_v(R.DAC_MID_CODE) == pytest.approx(1.6)
    assert hv.output_v(R.DAC_MID_CODE + 10_000) - hv.output_v(R.DAC_MID_CODE) == pytest.approx(
        52.7 * 10_000 / 32768 * 6.0, rel=0.01
    )
    assert hv.output_v(0) == -300.0 and hv.output_v(R.DAC_MAX_CODE) == 300.0


def test_pulse_respects_slew_clamp_and_balance() -> None:
    load = ElectrodeLoad(20_000, 0.3e-9)
    wave = pulse_wave(100.0, -100.0, load, 0.004, 200)
    dv_per_us = np.abs(np.diff(wave.voltage_v)) / 0.5
    assert dv_per_us.max() <= 8.0 + 1e-9
    assert np.abs(wave.current_a).max() <= 0.004 + 1e-12
    assert wave.sense_v == pytest.approx(80.0, rel=0.01)  # clamped at 4 mA x 20 kOhm
    assert abs(wave.current_a.sum()) < 0.01 * np.clip(wave.current_a, 0, None).sum()


def test_skin_impedance_drifts_with_sweat() -> None:
    clock = ManualClock()
    sim = GloveSimulator(clock, sweat_drop=0.25, sweat_tau_s=300.0)
    start = sim.load_at(0, round(clock.now() * 1e6)).resistance_ohm
    clock.advance(600)
    later = sim.load_at(0, round(clock.now() * 1e6)).resistance_ohm
    assert later < 0.8 * start


@pytest.mark.parametrize(
    ("kind", "flag"),
    [
        ("open", R.FaultFlag.OPEN),
        ("short", R.FaultFlag.SHORT),
        ("overcurrent", R.FaultFlag.OVERCURRENT),
    ],
)
def test_electrode_faults_are_detected_at_the_next_pulse(kind: str, flag: R.FaultFlag) -> None:
    sim, link, clock = board()
    # 10000 codes is about 97 V: 3-5.4 mA into 18-30 kOhm, inside an 8 mA clamp.
    start_pulsing(link, 0b1, code_delta=10_000, limit_ua=8000)
    clock.advance(0.05)
    link.write(R.HEARTBEAT, 7)
    sim.inject(kind, clock.now(), electrode=0)
    t_inj = clock.now()
    clock.advance(0.09)
    st = status(link)
    assert st.faults & flag and st.fault_electrode == 0
    first_after = min(r.start_us for r in sim.pulse_records(t_inj, clock.now())) / 1e6
    trace = render_trace(sim, first_after + 280e-6, clock.now(), 1_000_000)
    assert not np.any(trace.current_ma) and not np.any(trace.voltage_v)


def test_hv_test_mode_only_while_disarmed_and_senses_the_converter() -> None:
    sim, link, _clock = board()
    link.write(R.MODE, 1)
    link.write(R.HV_DAC, R.DAC_MID_CODE + 10_000)
    sensed = link.read_value(R.HV_SENSE_MV) / 1000
    assert sensed == pytest.approx(sim.converter.output_v(R.DAC_MID_CODE + 10_000), abs=0.1)
    link.write(R.ARM, R.ARM_KEY)
    assert link.read_value(R.ARM) == 0  # never stimulate with the test load connected
    link.write(R.MODE, 0)
    link.write(R.ARM, R.ARM_KEY)
    link.write(R.MODE, 1)
    assert status(link).faults & R.FaultFlag.CONFIG


def test_trace_any_window_any_rate_and_csv(tmp_path) -> None:  # type: ignore[no-untyped-def]
    sim, link, clock = board()
    start_pulsing(link, 0b1)
    t0 = clock.now()
    clock.advance(0.05)
    for rate in (100_000, 250_000, 1_000_000):
        tr = render_trace(sim, t0 + 0.00123, t0 + 0.00987, rate)
        assert tr.voltage_v.shape == (6, len(tr.t_s))
        assert np.allclose(np.diff(tr.t_s), 1 / rate)
    with pytest.raises(ValueError):
        render_trace(sim, t0, t0 + 0.01, 50_000)
    path = tmp_path / "trace.csv"
    rows = write_trace_csv(sim, path, t0, clock.now(), 100_000, origin_s=t0)
    lines = path.read_text().splitlines()
    assert lines[0] == "t_s,electrode,voltage_v,current_ma"
    assert len(lines) == rows + 1 and rows > 100
    currents = [float(line.split(",")[3]) for line in lines[1:]]
    assert max(abs(c) for c in currents) <= 5.0


def test_a_fault_met_by_a_running_pulse_also_stops_what_was_written_meanwhile() -> None:
    sim, link, clock = board()
    start_pulsing(link, 0b1, code_delta=10_000, limit_ua=8000)
    t0 = clock.now()
    clock.advance(0.06)
    link.write(R.HEARTBEAT, 1)
    burst2_us = min(r.start_us for r in sim.pulse_records(t0, clock.now())) + 66_670
    sim.inject("short", burst2_us / 1e6 - 0.001, electrode=0)
    clock.advance(burst2_us / 1e6 + 50e-6 - clock.now())  # inside the first pulse, before sensing
    link.write_amplitudes({0: (32768 + 9000, 32768 - 9000)})  # a regulation write
    clock.advance(0.05)
    link.write(R.HEARTBEAT, 2)
    assert status(link).faults & R.FaultFlag.SHORT
    starts = [r.start_us for r in sim.pulse_records(burst2_us / 1e6, clock.now())]
    assert starts == [burst2_us], "a pulse after the one that met the short"


def test_an_electrode_limit_holds_its_current_without_a_fault() -> None:
    sim, link, clock = board()
    # ~97 V into 18-30 kOhm would be 3-5.4 mA; electrode 0 is limited to 1 mA, electrode 1 not.
    link.write(R.ELECTRODE_LIMIT_UA, 1000, 10_000, 10_000, 10_000, 10_000, 10_000)
    start_pulsing(link, 0b11, code_delta=10_000, limit_ua=8000)
    t0 = clock.now()
    for beat in range(1, 4):  # 0.24 s: a few bursts
        clock.advance(0.08)
        link.write(R.HEARTBEAT, beat)
    assert not status(link).faults
    trace = render_trace(sim, t0, clock.now(), 1_000_000)
    assert np.abs(trace.current_of(0)).max() == pytest.approx(1.0, abs=1e-9)
    assert np.abs(trace.current_of(1)).max() > 3.0
    assert link.read_values(R.ELECTRODE_LIMIT_UA)[:6] == [1000] + [10_000] * 5
    # The board's own clamp binding is still an over-current.
    sim.inject("overcurrent", clock.now(), electrode=1)
    clock.advance(0.09)
    st = status(link)
    assert st.faults & R.FaultFlag.OVERCURRENT and st.fault_electrode == 1


def test_electrode_limits_out_of_range_are_config_faults() -> None:
    _sim, link, _clock = board()
    link.write(R.ELECTRODE_LIMIT_UA, *([1000] * 7))  # a six-electrode glove has no slot 6
    assert status(link).faults & R.FaultFlag.CONFIG
    link.write(R.FAULT_CLEAR, R.FAULT_CLEAR_KEY)
    link.write_bytes(R.ELECTRODE_LIMIT_UA.address + 2, R.ELECTRODE_LIMIT_UA.encode([10_001]))
    assert status(link).faults & R.FaultFlag.CONFIG
    link.write(R.FAULT_CLEAR, R.FAULT_CLEAR_KEY)
    link.write_bytes(R.ELECTRODE_LIMIT_UA.address + 4, R.ELECTRODE_LIMIT_UA.encode([250]))
    assert not status(link).faults
    assert link.read_values(R.ELECTRODE_LIMIT_UA)[2] == 250


def test_firmware_before_1_3_has_no_electrode_limits() -> None:
    clock = ManualClock()
    link = BoardLink(GloveSimulator(clock, firmware_minor=2))
    assert R.parse_identity(link.read(R.IDENTITY)).fw_minor == 2
    with pytest.raises(GloveFault, match=r"I2C write of ELECTRODE_LIMIT_UA failed"):
        link.write(R.ELECTRODE_LIMIT_UA, *([1000] * 6))
    with pytest.raises(GloveFault):
        link.read(R.ELECTRODE_LIMIT_UA)
