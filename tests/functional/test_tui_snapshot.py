"""Snapshot tests of the layout (pytest-textual-snapshot); update with --snapshot-update."""

from __future__ import annotations

from typing import Any

import pytest

from tests.fakes.tui_fakes import PIN, make_rig, until

SIZE = (100, 40)

pytest.importorskip("pytest_textual_snapshot")


def _loaded_app() -> tuple[Any, Any]:
    rig = make_rig()

    async def run_before(pilot: Any) -> None:
        await until(lambda: rig.backend.state().loaded, pilot)
        await pilot.pause()

    return rig.app, run_before


def test_reading_screen_layout(snap_compare: Any) -> None:
    """The word, its braille, the large dot diagram, position, status, controls, footer."""
    app, run_before = _loaded_app()
    assert snap_compare(app, terminal_size=SIZE, run_before=run_before)


def test_reading_screen_after_a_step_and_a_stronger_setting(snap_compare: Any) -> None:
    """Focus on Intensity (reverse video and a ▶ marker), raised once, one word on."""
    app, run_before = _loaded_app()
    press = ["n", *["tab"] * 8, "right"]
    assert snap_compare(app, press=press, terminal_size=SIZE, run_before=run_before)


def test_help_screen_layout(snap_compare: Any) -> None:
    app, run_before = _loaded_app()
    assert snap_compare(app, press=["f1"], terminal_size=SIZE, run_before=run_before)


def test_clinician_pin_screen_layout(snap_compare: Any) -> None:
    app, run_before = _loaded_app()
    assert snap_compare(app, press=["f5", "1", "2"], terminal_size=SIZE, run_before=run_before)


def test_profiles_screen_layout(snap_compare: Any) -> None:
    app, run_before = _loaded_app()
    assert snap_compare(app, press=["f3"], terminal_size=SIZE, run_before=run_before)


def test_comfort_screen_layout(snap_compare: Any) -> None:
    """Intensity, the marked values, Save, and the Guided calibration button (key G)."""
    app, run_before = _loaded_app()
    assert snap_compare(app, press=["f4"], terminal_size=SIZE, run_before=run_before)


def test_guided_calibration_screen_layout(snap_compare: Any) -> None:
    """After the PIN: method, Start, the question line, Yes, No, Cancel, Emergency stop."""
    app, run_before = _loaded_app()
    press = ["f4", "g", *PIN, "enter"]
    assert snap_compare(app, press=press, terminal_size=SIZE, run_before=run_before)
