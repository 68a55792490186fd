"""The glove as a braille output for the presenter."""

from __future__ import annotations

from drivers.braille_out.base import BrailleOutput
from drivers.braille_out.glove import GloveBraille
from drivers.cells import cell_from_dots
from drivers.glove import CellPresented
from tests.unit.drivers.glove.conftest import Rig


def test_glove_is_a_braille_output_showing_one_cell_at_a_time() -> None:
    assert issubclass(GloveBraille, BrailleOutput)
    assert GloveBraille.cells_at_once == 1
    assert GloveBraille.check() is False  # no /dev/i2c-* here: only the simulator


def test_show_presents_cells_on_the_electrodes() -> None:
    rig = Rig().open()
    out = GloveBraille(rig.driver, cell_s=0.2)
    rig.driver.wait(0.6)
    t0 = rig.clock.now()
    out.show([cell_from_dots([1, 4])], "c")
    rig.driver.wait(0.2)
    electrodes = {r.electrode for r in rig.sim.pulse_records(t0, rig.clock.now())}
    assert electrodes == {0, 3}
    out.show([cell_from_dots([1]), cell_from_dots([2])], "ab")  # blocks, one after the other
    assert [e.cell for e in rig.of(CellPresented)] == [0b1001, 0b1, 0b10]
    out.clear()
    t_clear = rig.clock.now()
    rig.driver.wait(0.1)
    assert not rig.sim.pulse_records(t_clear + 0.001, rig.clock.now())
    out.close()
    assert rig.driver.fault is None
