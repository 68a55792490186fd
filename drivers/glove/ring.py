"""A fixed-size record of the latest integers, 4 bytes each.

The board simulator keeps every heartbeat gap (200 a second while armed) for the benchmarks; a
deque of Python ints costs about 36 bytes a gap, so its latest million took 36 MB in the glove
service's locked memory. This keeps the same million in 4 MB.
"""

from __future__ import annotations

from array import array
from collections.abc import Iterable, Iterator

UINT32_MAX = 0xFFFF_FFFF


class IntRing:
    """The latest ``capacity`` integers in 0..2**32-1 (larger ones are kept as 2**32-1)."""

    def __init__(self, capacity: int) -> None:
        if capacity < 1:
            raise ValueError("a ring holds at least one value")
        self.capacity = capacity
        self._values = array("I")
        self._next = 0  # once full: the oldest value, overwritten next

    def append(self, value: int) -> None:
        value = min(max(int(value), 0), UINT32_MAX)
        if len(self._values) < self.capacity:
            self._values.append(value)
            return
        self._values[self._next] = value
        self._next = (self._next + 1) % self.capacity

    def extend(self, values: Iterable[int]) -> None:
        for value in values:
            self.append(value)

    def __len__(self) -> int:
        return len(self._values)

    def __iter__(self) -> Iterator[int]:
        """Oldest first."""
        yield from self._values[self._next :]
        yield from self._values[: self._next]
