"""The VISCA driver against a simulated EVI-D100 answering real bytes on a pseudo-terminal."""

from __future__ import annotations

import os
import time
import tty
from collections.abc import Iterator

import pytest

from drivers.errors import DeviceNotFound, HardwareFault
from drivers.ptz import visca_protocol as vp
from drivers.ptz.base import PtzError
from drivers.ptz.visca import ViscaCamera, ViscaError
from drivers.ptz.visca_sim import SimulatedViscaCamera


@pytest.fixture
def sim() -> Iterator[SimulatedViscaCamera]:
    s = SimulatedViscaCamera()
    yield s
    s.close()


@pytest.fixture
def cam(sim: SimulatedViscaCamera) -> Iterator[ViscaCamera]:
    c = ViscaCamera(sim.port, frames=lambda: b"frame", reply_timeout_s=0.3, settle_s=0)  # type: ignore[arg-type, return-value]
    yield c
    c.close()


def test_absolute_move_reaches_the_position_and_the_inquiry_reports_it(
    sim: SimulatedViscaCamera, cam: ViscaCamera
) -> None:
    pos = cam.move_to(12.5, -8.0, 4.0)
    assert sim.state.pan_steps == round(12.5 * 14.4)
    assert sim.state.tilt_steps == round(-8.0 * 14.4)
    assert pos.pan_deg == pytest.approx(12.5, abs=0.05)
    assert pos.tilt_deg == pytest.approx(-8.0, abs=0.05)
    assert pos.zoom == pytest.approx(4.0, rel=0.01)
    assert cam.retried == 0


def test_the_bytes_on_the_wire_are_visca(sim: SimulatedViscaCamera, cam: ViscaCamera) -> None:
    cam.move_to(-1.0, 2.0, 1.0)
    sent = sim.state.received
    assert sent[0] == bytes.fromhex("88 30 01 ff")  # address set
    assert sent[1] == bytes.fromhex("88 01 00 01 ff")  # IF_Clear
    pan = (-14) & 0xFFFF  # -1 degree = -14 steps, two's complement in nibbles
    expected = (
        bytes([0x81, 0x01, 0x06, 0x02, 0x18, 0x14])
        + bytes((pan >> s) & 0xF for s in (12, 8, 4, 0))
        + bytes([0, 0, 0x01, 0x0D])  # +2 degrees = 29 steps = 0x001D
        + b"\xff"
    )
    assert expected in sent
    assert bytes.fromhex("81 01 04 47 00 00 00 00 ff") in sent  # zoom direct, wide


def test_lost_replies_are_retried(sim: SimulatedViscaCamera, cam: ViscaCamera) -> None:
    sim.faults.drop_replies = 2
    cam.move_to(5.0, 5.0, 2.0)
    assert cam.retried == 2
    assert sim.state.pan_steps == 72


def test_a_full_command_buffer_is_waited_out(sim: SimulatedViscaCamera, cam: ViscaCamera) -> None:
    sim.faults.buffer_full = 1
    cam.move_to(3.0, 0.0, 1.0)
    assert cam.retried == 1 and sim.state.pan_steps == round(3 * 14.4)


def test_a_camera_that_never_answers_times_out(sim: SimulatedViscaCamera, cam: ViscaCamera) -> None:
    sim.faults.drop_replies = 100
    t0 = time.monotonic()
    with pytest.raises(HardwareFault, match="no reply"):
        cam.move_to(1.0, 1.0, 1.0)
    assert time.monotonic() - t0 < 3.0  # 4 tries of 0.3 s, not forever


def test_a_stalled_move_times_out(sim: SimulatedViscaCamera, cam: ViscaCamera) -> None:
    cam.move_timeout_s = 0.3
    sim.faults.stall = True
    with pytest.raises(HardwareFault, match="did not finish"):
        cam.move_to(1.0, 1.0, 1.0)


def test_an_error_reply_is_raised_with_its_meaning(
    sim: SimulatedViscaCamera, cam: ViscaCamera
) -> None:
    from drivers.ptz.base import PtzLimits

    cam.limits = PtzLimits(pan_deg=(-180.0, 180.0))  # let the camera itself refuse
    with pytest.raises(ViscaError, match="syntax error") as info:
        cam.move_to(150.0, 0.0, 1.0)
    assert info.value.code == 0x02
    assert sim.state.pan_steps == 0  # it did not move


def test_out_of_range_is_refused_before_anything_is_sent(
    sim: SimulatedViscaCamera, cam: ViscaCamera
) -> None:
    before = len(sim.state.received)
    with pytest.raises(PtzError, match="tilt"):
        cam.move_to(0.0, 40.0, 1.0)
    assert len(sim.state.received) == before


def test_no_camera_on_the_port() -> None:
    master, slave = os.openpty()
    tty.setraw(slave)
    try:
        with pytest.raises(DeviceNotFound):
            ViscaCamera(os.ttyname(slave), reply_timeout_s=0.2)
    finally:
        os.close(master)
        os.close(slave)


def test_missing_port_is_device_not_found() -> None:
    with pytest.raises(DeviceNotFound):
        ViscaCamera("/dev/does-not-exist-ptz")


def test_protocol_numbers_round_trip() -> None:
    for v in (-1440, -1, 0, 1, 360, 1440):
        assert vp.from_nibbles(vp.nibbles(v)) == v
    assert vp.zoom_to_position(1.0) == 0 and vp.zoom_to_position(10.0) == 0x4000
    assert vp.position_to_zoom(vp.zoom_to_position(4.0)) == pytest.approx(4.0, rel=1e-3)
    assert vp.parse_reply(bytes.fromhex("90 41 ff")).kind == "ack"
    assert vp.parse_reply(bytes.fromhex("90 51 ff")).kind == "completion"
    assert vp.parse_reply(bytes.fromhex("90 60 41 ff")).error_code == 0x41
    with pytest.raises(ValueError):
        vp.parse_reply(b"\x01\x02\xff")
