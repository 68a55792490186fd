"""`fingereye glove ...` as a user runs it, on the board simulator (no I2C bus here)."""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

import pytest

from app.braille import BrailleTranslator
from tests.cli_helpers import fingereye


def read_trace(path: Path) -> list[tuple[float, int, float, float]]:
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["t_s", "electrode", "voltage_v", "current_ma"]
    return [(float(t), int(e), float(v), float(i)) for t, e, v, i in rows[1:]]


def test_help_lists_the_three_actions() -> None:
    run = fingereye("glove", "--help")
    assert run.code == 0
    for action in ("calibrate-hv", "selftest", "stimulate"):
        assert action in run.out


def test_selftest_passes_on_the_simulator(fe_home: Path) -> None:
    run = fingereye("glove", "selftest", "--json")
    assert run.code == 0, run.err
    doc = run.json()
    assert doc["ok"] and doc["simulated"]
    names = [c["name"] for c in doc["checks"]]
    assert "identity" in names and "fault path: watchdog" in names
    assert "fault path: emergency stop" in names
    electrodes = [c for c in doc["checks"] if c["name"].startswith("electrode ")]
    assert len(electrodes) == 6
    assert all(10 < c["impedance_kohm"] < 40 for c in electrodes)
    watchdog = next(c for c in doc["checks"] if c["name"] == "fault path: watchdog")
    assert watchdog["trace_max_ma_after_fault"] == 0.0


def test_calibrate_hv_stores_the_line_per_glove(fe_home: Path) -> None:
    run = fingereye("glove", "calibrate-hv", "--sim", "--json")
    assert run.code == 0, run.err
    doc = run.json()
    assert 52 < doc["gain"] < 54 and abs(doc["offset_v"] - 1.6) < 0.1
    assert doc["r_squared"] > 0.9999 and doc["worst_residual_v"] < 2
    saved = Path(doc["saved"])
    assert saved.is_relative_to(fe_home) and saved.name == "FE-00F1E7E0.hv.json"
    assert (
        json.loads(saved.read_text())["gain"] == doc["gain"]
        or abs(json.loads(saved.read_text())["gain"] - doc["gain"]) < 1e-3
    )
    plain = fingereye("glove", "calibrate-hv")
    assert plain.code == 0 and "R²" in plain.out


def test_stimulate_presents_the_text_one_cell_at_a_time(tmp_path: Path) -> None:
    trace = tmp_path / "trace.csv"
    run = fingereye(
        "glove", "stimulate", "--text", "hi", "--grade", "1", "--intensity", "3",
        "--wpm", "60", "--trace", str(trace), "--json",
    )  # fmt: skip
    assert run.code == 0, run.err
    doc = run.json()
    expected = list(BrailleTranslator(1).translate("hi").cells)
    assert [c["cell"] for c in doc["cells"]] == expected
    starts = [c["t_s"] for c in doc["cells"]]
    assert starts == sorted(starts) and starts[1] - starts[0] >= 0.45  # 1 s word, 2 cells
    assert doc["intensity"]["used_ma"] == 3.0 and doc["faults"] == [] and not doc["stopped"]
    rows = read_trace(trace)
    assert len(rows) == doc["trace"]["rows"]
    assert max(abs(i) for *_x, i in rows) <= 3.0
    assert max(abs(v) for *_x, v, _i in rows) <= 300.0
    # Before the cells (t < 0) the impedance probe pulses every electrode once, held at
    # 0.25 mA by the board; from then on the electrodes that carried current are those of the
    # cells' dots (six-electrode map).
    assert {e for t, e, _v, i in rows if i != 0 and t < 0} == set(range(6))
    assert max(abs(i) for t, _e, _v, i in rows if t < 0) <= 0.25
    used = {e for t, e, _v, i in rows if i != 0 and t >= 0}
    dots = {d for c in expected for d in range(6) if c >> d & 1}
    assert used == dots


def test_stimulate_clamps_intensity_to_the_ceiling(tmp_path: Path) -> None:
    run = fingereye(
        "glove", "stimulate", "--text", "a", "--intensity", "12", "--ceiling", "4",
        "--wpm", "120", "--json",
    )  # fmt: skip
    assert run.code == 0, run.err
    doc = run.json()
    assert doc["intensity"]["requested_ma"] == 12 and doc["intensity"]["used_ma"] == 4.0
    assert doc["trace"]["max_abs_current_ma"] <= 4.0


def test_injected_fault_stops_stimulation_and_the_trace_shows_it(tmp_path: Path) -> None:
    trace = tmp_path / "trace.csv"
    run = fingereye(
        "glove", "stimulate", "--text", "hello", "--grade", "1", "--wpm", "30",
        "--inject", "short@0.5", "--trace", str(trace), "--json",
    )  # fmt: skip
    assert run.code == 6, run.err  # a safety stop
    doc = run.json()
    assert doc["stopped"] and [f["kind"] for f in doc["faults"]] == ["short"]
    assert len(doc["cells"]) < 5
    rows = read_trace(trace)
    after = [(t, i) for t, _e, _v, i in rows if t >= 0.5]
    active = [t for t, i in after if i != 0]
    assert active, "the short must be met by a pulse"
    # Nothing after the pulse that met the short (one pulse period at 350 Hz).
    assert max(active) - min(active) <= 1 / 350
    assert all(i == 0 for t, i in after if t > min(active) + 1 / 350)


def test_bad_options_get_one_line_and_an_exit_code() -> None:
    run = fingereye("glove", "stimulate", "--text", "a", "--inject", "fire@1")
    assert run.code == 2 and "Traceback" not in run.err
    assert "--inject wants FAULT@SECONDS" in run.err
    run = fingereye("glove", "stimulate", "--text", "a", "--intensity", "-1")
    assert run.code == 5 and len(run.err.strip().splitlines()) == 1
    run = fingereye("glove", "stimulate", "--text", "a", "--bus", "7")
    assert run.code == 4 and "no I2C bus 7" in run.err


def test_stimulate_with_a_profile_scales_each_electrode_by_its_gain(tmp_path: Path) -> None:
    gains = (1.0, 0.5, 0.0, 1.0, 0.25, 1.0)
    made = fingereye("profiles", "create", "ana", "intensity_ma=3", "comfort_max_ma=3")
    assert made.code == 0, made.err
    changed = fingereye("profiles", "set", "ana", "electrode_gains=" + ",".join(map(str, gains)))
    assert changed.code == 0, changed.err
    trace = tmp_path / "trace.csv"
    run = fingereye(
        "glove", "stimulate", "--profile", "ana", "--text", "fry", "--grade", "1",
        "--wpm", "20", "--sim", "--trace", str(trace), "--json",
    )  # fmt: skip
    assert run.code == 0, run.err
    doc = run.json()
    assert doc["settings"]["electrode_gains"] == list(gains)
    assert doc["intensity"]["used_ma"] == 3.0 and doc["intensity"]["limit_ma"] == 3.0
    # f r y: dots 1-6 all used. Every electrode's current, read off the simulator's own trace,
    # reaches the intensity times its gain and never more; the gain-0 electrode carries nothing.
    rows = read_trace(trace)
    for e, gain in enumerate(gains):
        peak = max((abs(i) for _t, el, _v, i in rows if el == e), default=0.0)
        assert peak <= 3.0 * gain + 1e-3, f"electrode {e}: {peak} mA"
        if gain:
            assert peak >= 0.95 * 3.0 * gain, f"electrode {e}: {peak} mA"
        else:
            assert peak == 0.0 and not [r for r in rows if r[1] == e and r[2] != 0]
    by_electrode = doc["trace"]["max_abs_current_ma_by_electrode"]
    assert by_electrode[2] == 0.0 and by_electrode[1] == pytest.approx(1.5, rel=0.05)


def test_stimulate_refuses_gains_for_another_glove() -> None:
    run = fingereye("glove", "stimulate", "--text", "a", "--gains", "1,1,1,1,1,1,1,0.5", "--sim")
    assert run.code == 5 and "8 electrode gains for a glove with 6 electrodes" in run.err
    assert "Traceback" not in run.err
    bad = fingereye("glove", "stimulate", "--text", "a", "--gains", "1,1,1,1,1,2", "--sim")
    assert bad.code == 5 and "electrode 6 gain 2 is outside 0-1" in bad.err


def test_headless_demo_with_a_profile_logs_per_electrode_currents_by_gain(fe_home: Path) -> None:
    import sqlite3

    gains = (1.0, 0.5, 0.0, 1.0, 0.25, 1.0)
    assert fingereye("profiles", "create", "ana", "intensity_ma=3", "comfort_max_ma=3").code == 0
    fingereye("profiles", "set", "ana", "electrode_gains=" + " ".join(map(str, gains)))
    run = fingereye(
        "demo", "--headless", "--seconds", "4", "--wpm", "120", "--no-speech", "--json",
        "--profile", "ana", timeout=90,
    )  # fmt: skip
    assert run.code == 0, run.err
    db = sqlite3.connect(fe_home / "data" / "fingereye.sqlite3")
    [(user,)] = db.execute("SELECT user FROM sessions").fetchall()
    assert user == "ana"  # the profile's log, as the TUI does
    peaks: dict[int, float] = {}
    for e, max_ma in db.execute("SELECT electrode, max_current_ma FROM electrode_samples"):
        peaks[e] = max(peaks.get(e, 0.0), max_ma)
    # The session log's per-electrode summary (the board's peak hold, edges included).
    assert 2 not in peaks, "the gain-0 electrode must never be pulsed"
    for e, gain in enumerate(gains):
        if gain:
            assert 0.8 * 3.0 * gain <= peaks[e] <= 3.0 * gain + 0.005, (e, peaks)


def test_follow_mode_refuses_an_unknown_profile_before_opening_anything() -> None:
    from tests.conftest import SCANS

    page = str(SCANS / "phototest.tif")
    run = fingereye("follow", "--simulate", page, "--mode", "braille", "--profile", "nobody")
    assert run.code == 5 and "no profile named 'nobody'" in run.err
    assert "Traceback" not in run.err


# ----------------------------------------------------------------- one holder of a real board
def _service_socket(bus: int) -> Path:
    from app.commands.glove import glove_service_address

    return glove_service_address(bus).socket_path


@pytest.mark.parametrize("action", ["selftest", "calibrate-hv"])
def test_maintenance_is_refused_while_the_glove_service_holds_the_board(
    fe_home: Path, action: str
) -> None:
    """`glove selftest`/`calibrate-hv` disarm the board and withhold its heartbeat: never while
    the glove service drives it for a reader (the service alone drives the board then)."""
    from drivers.glove.board_lock import hold_board

    with hold_board(_service_socket(7), "the glove service"):
        run = fingereye("glove", action, "--bus", "7")
    assert run.code == 4, run.err
    assert run.err.strip().splitlines() == [
        f"fingereye: the glove is in use by the glove service (pid {os.getpid()}): "
        "stop reading (or the service) first"
    ]
    # without the service the same command reaches the bus (absent here) and lets the board go
    run = fingereye("glove", action, "--bus", "7")
    assert run.code == 4 and "no I2C bus 7" in run.err, run.err
    with hold_board(_service_socket(7), "a test"):
        pass  # free again: the command released it


def test_the_glove_service_does_not_start_while_a_selftest_holds_the_board(
    fe_home: Path,
) -> None:
    from drivers.glove.board_lock import BoardInUse, hold_board
    from drivers.glove.service import open_service

    socket_path = _service_socket(7)
    with (
        hold_board(socket_path, "fingereye glove selftest"),
        pytest.raises(BoardInUse, match="in use by fingereye glove selftest"),
    ):
        open_service(socket_path, bus_number=7, db_path=None, use_realtime=False)
    # once the self-test let go, the service reaches the bus (absent here: its own error)
    with pytest.raises(Exception) as caught:
        open_service(socket_path, bus_number=7, db_path=None, use_realtime=False)
    assert not isinstance(caught.value, BoardInUse)
    with hold_board(socket_path, "a test"):
        pass  # and a service that failed to open its bus holds nothing
