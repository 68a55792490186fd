"""HV-converter identification: sweep DAC codes, read the sensed output, fit a least-squares line.

As in the glove's paper, the converter's input-to-output line (gain, offset) is measured and its
inverse used to command output voltages, cancelling the converter's error; that is also what keeps
the two phases of a pulse equal despite the converter's offset.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

from drivers.glove import registers as R
from drivers.glove.clock import Clock, RealClock
from drivers.glove.errors import CalibrationError
from drivers.glove.link import BoardLink

NOMINAL_GAIN = 53.0
GAIN_RANGE = (40.0, 66.0)
MIN_R_SQUARED = 0.999
MAX_RESIDUAL_V = 8.0
SWEEP_HALF_SPAN_CODES = 28_800  # stays inside the rails: about +-280 V


@dataclass(frozen=True)
class HvCalibration:
    """The converter's measured line: output_v = gain * input_v + offset_v."""

    gain: float
    offset_v: float
    r_squared: float
    worst_residual_v: float
    points: int
    serial: int | None = None
    measured_at: str = ""
    zero_code: float | None = None  # the code giving 0 V, from the points near zero

    def dac_code_for(self, output_v: float) -> int:
        """The DAC code that makes the converter output ``output_v``.

        Codes are placed symmetrically about the measured zero code, so +V and -V come out
        equal in magnitude (what keeps a pulse's two phases balanced) even where the best-fit
        line's offset is a few tens of millivolts off at zero.
        """
        volts_per_code = self.gain * R.DAC_FULL_SCALE_V / R.DAC_MID_CODE
        if self.zero_code is None:
            return R.dac_code_for_input_v((output_v - self.offset_v) / self.gain)
        code = round(self.zero_code + output_v / volts_per_code)
        return max(0, min(R.DAC_MAX_CODE, code))

    def predicted_v(self, dac_code: int) -> float:
        return self.gain * R.input_v_for_dac_code(dac_code) + self.offset_v

    def as_json(self) -> dict[str, object]:
        return asdict(self)

    @classmethod
    def from_json(cls, doc: dict[str, object]) -> HvCalibration:
        try:
            return cls(
                gain=float(doc["gain"]),  # type: ignore[arg-type]
                offset_v=float(doc["offset_v"]),  # type: ignore[arg-type]
                r_squared=float(doc["r_squared"]),  # type: ignore[arg-type]
                worst_residual_v=float(doc["worst_residual_v"]),  # type: ignore[arg-type]
                points=int(doc["points"]),  # type: ignore[call-overload]
                serial=None if doc.get("serial") is None else int(doc["serial"]),  # type: ignore[call-overload]
                measured_at=str(doc.get("measured_at", "")),
                zero_code=None if doc.get("zero_code") is None else float(doc["zero_code"]),  # type: ignore[arg-type]
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise CalibrationError(f"stored HV calibration is unreadable: {exc}") from exc

    def save(self, path: str | Path) -> None:
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        tmp = p.with_suffix(p.suffix + ".tmp")
        tmp.write_text(json.dumps(self.as_json(), indent=2) + "\n", encoding="utf-8")
        tmp.replace(p)  # atomic: a crash never leaves half a calibration

    @classmethod
    def load(cls, path: str | Path) -> HvCalibration:
        try:
            doc = json.loads(Path(path).read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise CalibrationError(f"cannot read HV calibration {path}: {exc}") from exc
        return cls.from_json(doc)


NOMINAL = HvCalibration(NOMINAL_GAIN, 0.0, math.nan, math.nan, 0, None, "nominal")


def fit_line(
    input_v: Sequence[float], output_v: Sequence[float]
) -> tuple[float, float, float, float]:
    """Least-squares line: (gain, offset, R squared, worst absolute residual)."""
    # In plain Python: the glove service fits this on every glove it opens, and NumPy alone
    # would add over 100 MB to its locked memory (mlockall).
    x = [float(v) for v in input_v]
    y = [float(v) for v in output_v]
    if len(x) != len(y):
        raise CalibrationError("an HV identification needs one output per input")
    if len(x) < 3 or max(x) == min(x):
        raise CalibrationError("an HV identification needs at least 3 distinct points")
    mean_x = math.fsum(x) / len(x)
    mean_y = math.fsum(y) / len(y)
    sxx = math.fsum((a - mean_x) ** 2 for a in x)
    sxy = math.fsum((a - mean_x) * (b - mean_y) for a, b in zip(x, y, strict=True))
    gain = sxy / sxx
    offset = mean_y - gain * mean_x
    residual = [b - (gain * a + offset) for a, b in zip(x, y, strict=True)]
    ss_tot = math.fsum((b - mean_y) ** 2 for b in y)
    r2 = 1.0 - math.fsum(r * r for r in residual) / ss_tot if ss_tot > 0 else 0.0
    return gain, offset, r2, max(abs(r) for r in residual)


ZERO_WINDOW_V = 12.0  # the points within this of 0 V locate the zero code
ZERO_POINTS = 16


def sweep_codes(points: int = 41) -> list[int]:
    """The full sweep, then a fine sweep about the nominal zero (small pulses need it most)."""
    lo, hi = R.DAC_MID_CODE - SWEEP_HALF_SPAN_CODES, R.DAC_MID_CODE + SWEEP_HALF_SPAN_CODES
    coarse = [round(lo + (hi - lo) * k / (points - 1)) for k in range(points)]
    span = round(ZERO_WINDOW_V / (NOMINAL_GAIN * R.DAC_FULL_SCALE_V / R.DAC_MID_CODE))
    fine = [
        round(R.DAC_MID_CODE - span + 2 * span * k / (ZERO_POINTS - 1)) for k in range(ZERO_POINTS)
    ]
    return coarse + fine


def zero_code_of(measured: Sequence[tuple[int, float]]) -> float:
    """The code at which the output crosses 0 V: a line through the points near zero."""
    near = [(c, v) for c, v in measured if abs(v) <= ZERO_WINDOW_V * 1.5]
    if len(near) < 3:
        raise CalibrationError("the HV sweep has too few points near 0 V to locate zero")
    _slope, intercept, _r2, _worst = fit_line([v for _c, v in near], [c for c, _v in near])
    return intercept  # code as a function of volts, at 0 V


def identify_hv(
    link: BoardLink,
    clock: Clock | None = None,
    points: int = 33,
    settle_s: float = 0.001,
    serial: int | None = None,
) -> tuple[HvCalibration, list[tuple[int, float]]]:
    """Sweep the converter on the board's test load and fit its line.

    The board must be disarmed: in HV test mode the electrodes are disconnected. Returns the
    calibration and the measured (DAC code, sensed volts) points.
    """
    clock = clock or RealClock()
    if link.read_value(R.ARM):
        raise CalibrationError("disarm the glove before identifying its HV converter")
    measured: list[tuple[int, float]] = []
    link.write(R.MODE, int(R.Mode.HV_TEST))
    try:
        for code in sweep_codes(points):
            link.write(R.HV_DAC, code)
            clock.sleep(settle_s)  # 8 V/us slew: 1 ms is ample for the test load to settle
            measured.append((code, link.read_value(R.HV_SENSE_MV) / 1000.0))
    finally:
        link.write(R.HV_DAC, R.DAC_MID_CODE)
        link.write(R.MODE, int(R.Mode.STIMULATE))
    xs = [R.input_v_for_dac_code(c) for c, _ in measured]
    ys = [v for _, v in measured]
    gain, offset, r2, worst = fit_line(xs, ys)
    cal = HvCalibration(
        gain,
        offset,
        r2,
        worst,
        len(measured),
        serial,
        time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        zero_code_of(measured),
    )
    check_calibration(cal)
    return cal, measured


def check_calibration(cal: HvCalibration) -> None:
    lo, hi = GAIN_RANGE
    if not lo <= cal.gain <= hi:
        raise CalibrationError(f"HV converter gain {cal.gain:.2f} is outside {lo}-{hi}")
    if cal.r_squared < MIN_R_SQUARED:
        raise CalibrationError(f"HV converter line fits poorly (R² {cal.r_squared:.5f})")
    if cal.worst_residual_v > MAX_RESIDUAL_V:
        raise CalibrationError(
            f"HV converter departs {cal.worst_residual_v:.1f} V from its line "
            f"(max {MAX_RESIDUAL_V} V)"
        )
