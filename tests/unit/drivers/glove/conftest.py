"""A simulated glove on a manual clock, so tests run in simulated time and never sleep."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from drivers.glove import GloveDriver, GloveSimulator, ManualClock, StimulationSettings
from drivers.glove.events import GloveEvent


class Rig:
    def __init__(self, settings: StimulationSettings | None = None, electrodes: int = 6) -> None:
        self.clock = ManualClock()
        self.sim = GloveSimulator(self.clock, electrodes=electrodes, sweat_drop=0.0)
        self.events: list[GloveEvent] = []
        self.driver = GloveDriver(
            self.sim, settings or StimulationSettings(), clock=self.clock, background=False
        )
        self.driver.add_listener(self.events.append)

    def open(self) -> Rig:
        self.driver.open()
        return self

    def of(self, kind: type) -> list:  # type: ignore[type-arg]
        return [e for e in self.events if isinstance(e, kind)]


@pytest.fixture
def rig() -> Iterator[Rig]:
    r = Rig().open()
    yield r
    r.driver.close()
