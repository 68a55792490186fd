"""The CI slice of the 10^6-command safety soak (benchmarks/glove_soak.py), and proof that its
checks of every pulse can fail."""

from __future__ import annotations

import dataclasses

import pytest

from benchmarks.glove_soak import soak
from drivers.glove import StimulationSettings
from drivers.glove.trace_checks import check_every_pulse, run_sequence


@pytest.mark.slow
def test_a_slice_of_the_soak_finds_no_pulse_over_a_limit() -> None:
    result = soak(4000, workers=1, seed=3)
    assert result["commands"] >= 4000
    assert result["faulted_share"] >= 0.5  # faults in at least half of the sequences
    assert result["pulses"] > 1000  # every one of them rendered and checked
    assert result["samples_over_limit"] == 0, result["violation_examples"]
    assert result["unbalanced"] == 0 and result["after_fault"] == 0, result["violation_examples"]
    assert result["overlapping"] == 0


def _stimulated() -> object:
    s = StimulationSettings(profile_intensity_ma=4.0, clinician_ceiling_ma=5.0)
    return run_sequence(s, [("cell", 0x3F, None), ("wait", 0.3), ("stop",), ("wait", 0.1)])


def test_the_checks_see_a_pulse_over_the_limit_in_force() -> None:
    out = _stimulated()
    assert check_every_pulse(out).violations == []  # type: ignore[arg-type]
    lowered = dataclasses.replace(out, limits=[(out.t0, 1.0)])  # type: ignore[type-var]
    verdict = check_every_pulse(lowered)
    assert verdict.over_limit and verdict.samples_over_limit > 0


def test_the_checks_see_output_after_a_fault() -> None:
    out = _stimulated()
    t_fault = out.t0 + 0.05  # as if a fault had come while the cell was on
    index = sum(1 for t, *_ in out.bus.log if t <= t_fault)  # type: ignore[attr-defined]
    early = dataclasses.replace(out, deadlines=[(t_fault, index)])  # type: ignore[type-var]
    assert check_every_pulse(early).after_fault


def test_the_checks_see_a_charge_imbalance(monkeypatch: pytest.MonkeyPatch) -> None:
    out = _stimulated()
    verdict = check_every_pulse(out)  # type: ignore[arg-type]
    assert verdict.pulses > 10 and verdict.unbalanced == []
    sim = out.sim  # type: ignore[attr-defined]
    real = sim.pulse_records

    def lopsided(t0_s: float, t1_s: float) -> list[object]:
        # A board whose first phase is 50 % stronger than its second: net charge on the skin.
        out_ = []
        for rec in real(t0_s, t1_s):
            amps = rec.wave.current_a.copy()
            amps[amps > 0] *= 1.5
            wave = dataclasses.replace(rec.wave, current_a=amps)
            out_.append(dataclasses.replace(rec, wave=wave))
        return out_

    monkeypatch.setattr(sim, "pulse_records", lopsided)
    assert check_every_pulse(out).unbalanced  # type: ignore[arg-type]
