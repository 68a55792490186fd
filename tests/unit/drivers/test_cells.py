from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from drivers.cells import (
    EIGHT_ELECTRODES,
    SIX_ELECTRODES,
    ElectrodeMap,
    cell_from_dots,
    dots_label,
    dots_of,
    from_unicode,
    to_unicode,
)


def test_bit_n_minus_1_is_dot_n() -> None:
    assert cell_from_dots([1]) == 0x01
    assert cell_from_dots([1, 2, 5]) == 0b10011  # the letter h
    assert cell_from_dots([7, 8]) == 0xC0
    assert to_unicode([cell_from_dots([1, 2, 5])]) == "⠓"


def test_unicode_round_trip_and_blank() -> None:
    assert from_unicode("⠓⠀⠊") == [0x13, 0, 0x0A]
    assert from_unicode("⠓ ⠊") == [0x13, 0, 0x0A]
    with pytest.raises(ValueError):
        from_unicode("h")


@given(st.integers(0, 255))
def test_dots_and_cells_are_inverse(cell: int) -> None:
    assert cell_from_dots(dots_of(cell)) == cell
    assert from_unicode(to_unicode([cell])) == [cell]


def test_invalid_cells_and_dots_are_refused() -> None:
    with pytest.raises(ValueError):
        cell_from_dots([9])
    with pytest.raises(ValueError):
        to_unicode([256])


def test_dots_label_reads_as_a_person_says_it() -> None:
    assert dots_label(cell_from_dots([1, 2, 5])) == "dots 1 2 5"
    assert dots_label(0) == "blank"


@given(st.integers(0, 63))
def test_six_electrode_map_round_trip(cell: int) -> None:
    assert SIX_ELECTRODES.cell_for_mask(SIX_ELECTRODES.electrode_mask(cell)) == cell


def test_eight_electrode_map_puts_dot_7_after_dot_3() -> None:
    assert EIGHT_ELECTRODES.electrode_mask(cell_from_dots([7])) == 1 << 3
    assert EIGHT_ELECTRODES.electrode_mask(cell_from_dots([4])) == 1 << 4


def test_electrode_map_must_be_a_permutation() -> None:
    with pytest.raises(ValueError):
        ElectrodeMap((0, 0, 1, 2, 3, 4))
    with pytest.raises(ValueError):
        ElectrodeMap((0, 1, 2))
