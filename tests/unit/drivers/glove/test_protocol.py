"""Register-level tests: the bytes on the wire match drivers/glove/REGISTERS.md."""

from __future__ import annotations

import itertools
from pathlib import Path

import pytest

from drivers.glove import GloveDriver, GloveNotFound, GloveSimulator, ManualClock
from drivers.glove import registers as R
from drivers.glove.errors import GloveFault
from drivers.glove.link import BoardLink
from drivers.glove.pec import crc8
from tests.fakes.i2c import RecordingBus, RegisterArrayBus

A = 0x2A


def test_crc8_is_smbus_pec() -> None:
    assert crc8(b"123456789") == 0xF4  # the CRC-8/SMBUS check value
    assert crc8([]) == 0


def test_register_document_ships_in_the_package() -> None:
    doc = Path(R.__file__).with_name("REGISTERS.md").read_text(encoding="utf-8")
    for reg in R.REGISTERS:
        assert reg.name in doc, f"{reg.name} is not documented"


def test_registers_are_data_without_overlaps() -> None:
    spans = sorted((r.address, r.address + r.size, r.name) for r in R.REGISTERS)
    for (_a0, end, name), (start, _e1, other) in itertools.pairwise(spans):
        assert end <= start, f"{name} overlaps {other}"
    assert all(r.size + 1 <= R.MAX_BLOCK_BYTES for r in R.REGISTERS if "r" in r.access)


@pytest.fixture
def wire() -> tuple[RecordingBus, GloveDriver, ManualClock]:
    clock = ManualClock()
    bus = RecordingBus(GloveSimulator(clock, serial=0x00F1E7E0))
    driver = GloveDriver(bus, clock=clock, background=False)
    return bus, driver, clock


def test_open_reads_identity_and_arms_with_the_documented_bytes(wire) -> None:  # type: ignore[no-untyped-def]
    bus, driver, _clock = wire
    driver.open()
    first = bus.transfers[0]
    assert (first.op, first.register) == ("read", 0x00)
    assert first.data == (0xE7, 0x01, 0x03, 0x06, 0xE0, 0xE7, 0xF1, 0x00, 0x7D)
    assert (0x00, 0xD8) in bus.writes(0x10)  # disarm before anything else
    assert (0x5A, 0x73) in bus.writes(0x12)
    assert bus.writes(0x20) == [(0x64, 0x00, 0x46)]  # phase width 100 us
    assert bus.writes(0x22) == [(0x5E, 0x01, 0xEC)]  # 350 Hz
    assert bus.writes(0x24) == [(0x06, 0x67)]  # 6 pulses per burst
    assert bus.writes(0x25) == [(0x0F, 0x4D)]  # 15 bursts per second
    assert bus.writes(0x26) == [(0xD0, 0x07, 0x35)]  # 2000 uA clamp (the default 2 mA)
    assert (0x01, 0xCA) in bus.writes(0x11) and (0x00, 0xCD) in bus.writes(0x11)
    assert bus.writes(0x10)[-1] == (0xA5, 0xAA)  # armed last
    # Firmware 1.3: every electrode's own limit at 0 before arming (the soft start), as in
    # REGISTERS.md.
    assert bus.writes(0xA0)[0] == (0,) * 12 + (0x07,)
    driver.close()
    assert bus.writes(0x10)[-1] == (0x00, 0xD8)


def test_a_cell_is_one_dot_mask_write(wire) -> None:  # type: ignore[no-untyped-def]
    bus, driver, _clock = wire
    driver.open()
    driver.set_intensity(2.0)
    driver.wait(0.5)  # ramp to 2 mA
    bus.transfers.clear()
    driver.present_cell(0x13)  # dots 1 2 5
    assert bus.writes(0x30) == [(0x13, 0x0F)]
    driver.blank()
    assert bus.writes(0x30)[-1] == (0x00, 0x76)
    driver.close()


def test_heartbeats_count_with_pec(wire) -> None:  # type: ignore[no-untyped-def]
    bus, driver, _clock = wire
    driver.open()
    bus.transfers.clear()
    driver.wait(0.1)
    beats = bus.writes(0x13)
    assert len(beats) == 5  # every 20 ms
    for (value, pec), (next_value, _p) in itertools.pairwise(beats):
        assert next_value == (value + 1) & 0xFF
        assert pec == crc8([A << 1, 0x13, value])
    driver.close()


def test_amplitude_writes_cover_consecutive_electrodes_atomically() -> None:
    fake = RegisterArrayBus(A)
    link = BoardLink(fake)
    link.write_amplitudes({0: (40000, 25000), 1: (40001, 25001), 4: (33000, 32000)})
    assert [reg for reg, _ in fake.written] == [0x40, 0x50]
    _reg, data = fake.written[0]
    assert list(data[:-1]) == [0x40, 0x9C, 0xA8, 0x61, 0x41, 0x9C, 0xA9, 0x61]
    assert data[-1] == crc8([0x54, 0x40, *data[:-1]])


def test_a_wrong_read_pec_is_a_crc_fault() -> None:
    fake = RegisterArrayBus(A, corrupt_reads=True)
    fake.registers[0:8] = bytes([0xE7, 1, 2, 6, 0, 0, 0, 0])
    with pytest.raises(GloveFault) as info:
        BoardLink(fake).read(R.IDENTITY)
    assert info.value.kind == "crc"


def test_wrong_identity_or_firmware_is_refused() -> None:
    fake = RegisterArrayBus(A)
    fake.registers[0:8] = bytes([0x42, 1, 2, 6, 0, 0, 0, 0])
    with pytest.raises(GloveNotFound, match="not a Finger-Eye glove"):
        GloveDriver(fake, background=False).open()
    fake.registers[0:8] = bytes([0xE7, 2, 0, 6, 0, 0, 0, 0])
    with pytest.raises(GloveNotFound, match=r"firmware 2\.0"):
        GloveDriver(fake, background=False).open()
    # Nothing was armed on a board the driver does not know.
    assert all(reg != R.ARM.address for reg, _ in fake.written)


def test_wrong_address_is_not_found() -> None:
    sim = GloveSimulator(ManualClock())
    with pytest.raises(GloveFault, match="I2C read"):
        GloveDriver(sim, address=0x2B, background=False).open()


def test_no_hardware_is_touched_at_import() -> None:
    import subprocess
    import sys

    code = (
        "import builtins, drivers.glove, drivers.glove.driver, drivers.glove.simulator\n"
        "import drivers.braille_out.glove\n"
        "import sys; print('smbus2' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_electrode_limits_frame_is_the_documented_one() -> None:
    clock = ManualClock()
    bus = RecordingBus(GloveSimulator(clock))
    BoardLink(bus).write(R.ELECTRODE_LIMIT_UA, 1000, 500, 0, 1000, 250, 1000)
    assert bus.writes(0xA0) == [
        (0xE8, 0x03, 0xF4, 0x01, 0x00, 0x00, 0xE8, 0x03, 0xFA, 0x00, 0xE8, 0x03, 0xAE)
    ]
