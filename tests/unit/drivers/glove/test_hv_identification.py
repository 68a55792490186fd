"""HV-converter identification: the fitted line recovers the simulated converter and is used."""

from __future__ import annotations

import math

import pytest

from drivers.glove import CalibrationError, GloveSimulator, HvCalibration, ManualClock
from drivers.glove import registers as R
from drivers.glove.hv_identification import fit_line, identify_hv
from drivers.glove.link import BoardLink
from drivers.glove.physics import HvConverterModel


def test_fit_line_on_exact_points() -> None:
    gain, offset, r2, worst = fit_line([-1, 0, 1, 2], [-51, 2, 55, 108])
    assert gain == pytest.approx(53.0) and offset == pytest.approx(2.0)
    assert r2 == pytest.approx(1.0) and worst == pytest.approx(0.0, abs=1e-9)


def test_fit_line_reports_its_worst_residual() -> None:
    _g, _o, r2, worst = fit_line([0, 1, 2, 3, 4], [0, 1, 2, 3, 5])
    # slope 1.2, intercept -0.2: residuals 0.2, 0, -0.2, -0.4, 0.4
    assert r2 < 1.0 and worst == pytest.approx(0.4, abs=1e-9)


@pytest.mark.parametrize(("gain", "offset"), [(52.7, 1.6), (54.1, -2.3), (51.0, 0.4)])
def test_identification_recovers_the_converter(gain: float, offset: float) -> None:
    clock = ManualClock()
    sim = GloveSimulator(clock, converter=HvConverterModel(gain=gain, offset_v=offset))
    cal, points = identify_hv(BoardLink(sim), clock, serial=sim.identity.serial)
    # The cubic non-linearity lowers the best-fit gain a little below the small-signal gain.
    assert cal.gain == pytest.approx(gain, rel=0.01)
    assert cal.offset_v == pytest.approx(offset, abs=0.05)
    assert cal.r_squared > 0.9999 and 0 < cal.worst_residual_v < 2.0
    assert len(points) == cal.points and cal.serial == sim.identity.serial
    # The board is back in stimulate mode, with its test DAC at mid-scale.
    assert BoardLink(sim).read_value(R.MODE) == 0


def test_identified_line_commands_output_voltages() -> None:
    clock = ManualClock()
    sim = GloveSimulator(clock)
    cal, _ = identify_hv(BoardLink(sim), clock)
    for volts in (-250.0, -40.0, 5.0, 60.0, 200.0):
        assert sim.converter.output_v(cal.dac_code_for(volts)) == pytest.approx(volts, abs=0.6)
    for volts in (5.0, 20.0, 150.0):  # the two phases come out equal in magnitude
        plus = sim.converter.output_v(cal.dac_code_for(volts))
        minus = sim.converter.output_v(cal.dac_code_for(-volts))
        assert abs(plus + minus) < 0.005 * volts


def test_identification_refuses_while_armed() -> None:
    clock = ManualClock()
    sim = GloveSimulator(clock)
    link = BoardLink(sim)
    link.write(R.ARM, R.ARM_KEY)
    with pytest.raises(CalibrationError, match="disarm"):
        identify_hv(link, clock)


def test_implausible_converter_is_rejected() -> None:
    clock = ManualClock()
    sim = GloveSimulator(clock, converter=HvConverterModel(gain=30.0))
    with pytest.raises(CalibrationError, match="gain"):
        identify_hv(BoardLink(sim), clock)


def test_calibration_is_stored_per_glove(tmp_path) -> None:  # type: ignore[no-untyped-def]
    clock = ManualClock()
    sim = GloveSimulator(clock, serial=0x1234)
    cal, _ = identify_hv(BoardLink(sim), clock, serial=0x1234)
    path = tmp_path / "glove" / "FE-00001234.hv.json"
    cal.save(path)
    again = HvCalibration.load(path)
    assert again == cal
    path.write_text("{not json")
    with pytest.raises(CalibrationError):
        HvCalibration.load(path)
    assert math.isnan(HvCalibration(53, 0, math.nan, math.nan, 0).r_squared)
