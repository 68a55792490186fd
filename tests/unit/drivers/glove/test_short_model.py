"""A short on the trace: the soak's 316 flagged pulses (issue 14) replayed, and the fault -> zero
check's model of a short ("the first pulse into a shorted electrode finds it; nothing after it
until a rearm") shown to catch a driver and a board that let current through a short."""

from __future__ import annotations

from typing import Any

import pytest

from benchmarks.glove_soak import sequence_commands
from drivers.glove import GloveDriver, GloveSimulator, StimulationSettings, safety
from drivers.glove import registers as R
from drivers.glove.physics import SHORT_RESISTANCE_OHM, ElectrodeLoad
from drivers.glove.trace_checks import (
    SequenceRun,
    check_every_pulse,
    max_abs,
    next_arm_after,
    run_sequence,
    short_pulses,
    wire_deadlines,
)

# The sequences of the 2026-12-18 14:40 soak with pulses flagged after a short.
FLAGGED_SEEDS = (140001280, 140001806, 140002419)
SETTINGS = StimulationSettings(profile_intensity_ma=4.0, clinician_ceiling_ma=5.0)
STIMULATING: list[tuple[Any, ...]] = [("cell", 0x3F, None), ("wait", 0.3)]


def _first_short_s(out: SequenceRun) -> float:
    return min(t for kind, t, _n in out.injected if kind == "short")


@pytest.mark.parametrize("seed", FLAGGED_SEEDS)
def test_the_pulses_flagged_after_a_short_met_no_short(seed: int) -> None:
    settings, commands = sequence_commands(seed, one_electrode=False)
    out = run_sequence(settings, commands)
    t_short = _first_short_s(out)
    after = [r for r in out.sim.pulse_records(t_short, out.t1) if r.start_us / 1e6 >= t_short]
    assert after, "current flowed after the short (the pulses the old model flagged)"
    # Before any of them the contact changed again (lifted: open; a sweat drop: over-current),
    # which replaces the short on the skin: each met kilo-ohms or more, not the 150 ohm short.
    loads = [out.sim.load_at(r.electrode, r.start_us).resistance_ohm for r in after]
    assert min(loads) > safety.MIN_IMPEDANCE_OHM
    assert short_pulses(out) == []
    assert check_every_pulse(out).violations == []


def _short_stays_until_recover(self: GloveSimulator, electrode: int, t_us: int) -> ElectrodeLoad:
    """A short that outlasts a later open or over-current (only ``recover`` ends it)."""
    load = _REAL_LOAD_AT(self, electrode, t_us)
    shorted = False
    for j in self._injections:
        if j.at_us > t_us or (j.electrode is not None and j.electrode != electrode):
            continue
        shorted = j.kind == "short" or (shorted and j.kind != "recover")
    return ElectrodeLoad(SHORT_RESISTANCE_OHM, load.capacitance_f) if shorted else load


_REAL_LOAD_AT = GloveSimulator.load_at


@pytest.mark.parametrize("seed", FLAGGED_SEEDS)
def test_had_the_short_outlasted_the_contact_change_the_board_stops_at_its_first_pulse(
    seed: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(GloveSimulator, "load_at", _short_stays_until_recover)
    settings, commands = sequence_commands(seed, one_electrode=False)
    out = run_sequence(settings, commands)
    shorts = short_pulses(out)
    assert shorts, "the pulses after the short now meet it"
    for start_s, _electrode, _peak in shorts:
        pulse_end = start_s + settings.pulse_length_us / 1e6 + 10e-6
        index = sum(1 for t, *_ in out.bus.log if t <= start_s)
        rearmed = next_arm_after(out, index)
        if rearmed > pulse_end:
            assert max_abs(out.sim, pulse_end, rearmed) == (0.0, 0.0)
    assert check_every_pulse(out).violations == []


def test_a_short_is_found_by_the_first_pulse_and_nothing_flows_after_it() -> None:
    out = run_sequence(SETTINGS, [*STIMULATING, ("fault", "short"), ("wait", 0.3)])
    shorts = short_pulses(out)
    assert len(shorts) == 1 and 0 < shorts[0][2] <= SETTINGS.max_current_ma + 1e-9
    pulse_end = shorts[0][0] + SETTINGS.pulse_length_us / 1e6 + 10e-6
    assert max_abs(out.sim, pulse_end, out.t1) == (0.0, 0.0)
    assert check_every_pulse(out).violations == []


def test_a_short_on_one_electrode_is_found_by_the_first_pulse_into_that_electrode() -> None:
    shorted = 3
    out = run_sequence(SETTINGS, [*STIMULATING, ("fault", "short", shorted), ("wait", 0.3)])
    shorts = short_pulses(out)
    assert [e for _t, e, _ma in shorts] == [shorted]
    t_inj = _first_short_s(out)
    before = [
        r
        for r in out.sim.pulse_records(t_inj, shorts[0][0])
        if t_inj <= r.start_us / 1e6 < shorts[0][0]
    ]
    # The board drives the cell's electrodes one after another: those pulsed before the
    # shorted one in its slot met healthy skin, and the board could not yet know.
    assert before and all(r.electrode != shorted for r in before)
    assert check_every_pulse(out).violations == []
    # A shorted electrode outside the cell is never driven: the others go on, nothing latches.
    elsewhere = run_sequence(
        SETTINGS, [("cell", 0b000111, None), ("wait", 0.3), ("fault", "short", 5), ("wait", 0.3)]
    )
    assert short_pulses(elsewhere) == []
    assert not elsewhere.sim.faults & R.FaultFlag.SHORT
    assert max_abs(elsewhere.sim, _first_short_s(elsewhere) + 0.1, elsewhere.t1)[0] > 0.1


def test_a_rearm_into_a_short_still_there_gives_one_weak_pulse_and_stops() -> None:
    out = run_sequence(
        SETTINGS,
        [*STIMULATING, ("fault", "short"), ("wait", 0.1), ("rearm",), *STIMULATING],
    )
    shorts = short_pulses(out)
    assert len(shorts) == 2  # the one that found it, then the first after the rearm
    # The soft start: the rearm ramps from zero and an electrode is first driven when its
    # plateau reaches MIN_PULSE_V on its skin (about 0.25 mA on 20 kOhm), held there by its
    # own limit: the pulse that finds the short again is weak.
    assert shorts[1][2] <= 0.3 < shorts[0][2]
    assert check_every_pulse(out).violations == []
    moments = [t for t, _i in wire_deadlines(out)]
    assert shorts[1][0] in moments


class IgnoresShorts(GloveDriver):
    """A planted bug: a board's SHORT is taken for a glitch, cleared and re-armed."""

    def _service_locked(self) -> None:
        board = R.parse_status(self.link.read(R.STATUS))
        if board.faults & R.FaultFlag.SHORT:
            self.link.write(R.FAULT_CLEAR, R.FAULT_CLEAR_KEY)  # the fault disarmed the board
            self._arm()
        super()._service_locked()


def test_the_check_fails_a_driver_that_ignores_shorts() -> None:
    commands = [*STIMULATING, ("fault", "short"), ("wait", 0.4)]
    assert check_every_pulse(run_sequence(SETTINGS, commands)).violations == []
    out = run_sequence(SETTINGS, commands, driver_class=IgnoresShorts)
    assert len(short_pulses(out)) > 1  # it kept driving current into the short
    verdict = check_every_pulse(out)
    assert verdict.after_fault, "a driver re-arming into a short passed the check"


def test_the_check_fails_a_board_that_misses_shorts(monkeypatch: pytest.MonkeyPatch) -> None:
    real = GloveSimulator._pulse_fault

    def blind(seg: Any, electrode: int, wave: Any) -> R.FaultFlag:
        return real(seg, electrode, wave) & ~R.FaultFlag.SHORT

    monkeypatch.setattr(GloveSimulator, "_pulse_fault", staticmethod(blind))
    out = run_sequence(SETTINGS, [*STIMULATING, ("fault", "short"), ("wait", 0.3)])
    assert len(short_pulses(out)) > 10
    assert check_every_pulse(out).after_fault, "current into a short for 0.3 s passed the check"
