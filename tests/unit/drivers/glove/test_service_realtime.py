"""The glove service's threads and real-time scheduling, read from the kernel.

Where SCHED_FIFO is granted every thread of the service is on it (the heartbeat above the rest),
so no ordinary process can preempt a thread that holds the interpreter lock or the driver's lock
while the heartbeat waits for it. Where it is refused, the service says so in its log and its
``hello`` answer, and the glove still works."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from drivers.glove import realtime
from drivers.glove.client import GloveClient, ServiceAddress, connect_glove, socket_path_for
from drivers.glove.settings import StimulationSettings

ROOT = Path(__file__).resolve().parents[4]
ALL_DOTS = 0b111111


def fifo_granted(prefix: list[str] | None = None) -> bool:
    """Whether a process started like the service (``prefix``) may use SCHED_FIFO."""
    code = "import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(20))"
    done = subprocess.run([*(prefix or []), sys.executable, "-c", code], capture_output=True)
    return done.returncode == 0


def threads_of(pid: int) -> dict[int, tuple[int, int]]:
    """Each thread of ``pid``: (scheduling policy, real-time priority), as the kernel has it."""
    out = {}
    for tid in (int(t) for t in os.listdir(f"/proc/{pid}/task")):
        try:
            out[tid] = (os.sched_getscheduler(tid), os.sched_getparam(tid).sched_priority)
        except ProcessLookupError:  # a thread that just ended
            continue
    return out


def pulses_while_a_cell_is_shown(glove: GloveClient) -> int:
    glove.set_intensity(1.0)
    t0 = time.monotonic()
    glove.present_cell(ALL_DOTS, 0.3)
    glove.wait(0.4)
    return len(glove.request("pulses", t0_s=t0, t1_s=time.monotonic()))


@pytest.fixture
def address(tmp_path: Path) -> Iterator[ServiceAddress]:
    addr = ServiceAddress(
        socket_path_for(tmp_path / "run", None),
        log_path=tmp_path / "service.log",
        idle_exit_s=3.0,
    )
    yield addr
    addr.socket_path.unlink(missing_ok=True)  # the idle service sees it gone and exits


@pytest.mark.skipif(not fifo_granted(), reason="SCHED_FIFO is not granted here")
def test_every_thread_of_the_service_is_real_time_with_the_heartbeat_on_top(
    address: ServiceAddress,
) -> None:
    glove = connect_glove(address, settings=StimulationSettings(profile_intensity_ma=1.0))
    try:
        assert glove.realtime == {"memory_locked": True, "heartbeat_fifo": True}
        assert glove.service_pid is not None
        assert pulses_while_a_cell_is_shown(glove) > 0
        # a trace is rendered at ordinary priority; afterwards that thread is back on FIFO
        glove.trace(time.monotonic() - 0.05, time.monotonic(), 100_000)
        python_threads = glove.request("status")["threads"]
        kernel = threads_of(glove.service_pid)
    finally:
        glove.close()
    # Every thread that runs Python (and so can hold the interpreter lock), as the kernel has
    # it; threads of C libraries (a BLAS pool) never take that lock.
    seen = {name: kernel[tid] for name, tid in python_threads.items()}
    assert {"MainThread", "glove-client-1", "glove-events", "glove-heartbeat"} <= set(seen)
    assert seen.pop("glove-heartbeat") == (os.SCHED_FIFO, realtime.FIFO_PRIORITY)
    assert set(seen.values()) == {(os.SCHED_FIFO, realtime.CLIENT_PRIORITY)}


NO_RT = ["setpriv", "--bounding-set=-sys_nice", "--inh-caps=-sys_nice"]


@pytest.mark.skipif(shutil.which("setpriv") is None, reason="no setpriv (util-linux)")
def test_where_real_time_is_refused_the_service_logs_it_and_the_glove_still_works(
    tmp_path: Path,
) -> None:
    if (os.getuid() == 0 and fifo_granted(NO_RT)) or (os.getuid() != 0 and fifo_granted()):
        pytest.skip("cannot take SCHED_FIFO away here")
    prefix = NO_RT if os.getuid() == 0 else []
    sock = socket_path_for(tmp_path / "run", None)
    log = tmp_path / "service.log"
    service = subprocess.Popen(
        [*prefix, sys.executable, "-m", "drivers.glove.service", "--socket", str(sock), "--sim",
         "--log", str(log), "--idle-exit-s", "3"],
        cwd=ROOT,
    )  # fmt: skip
    try:
        end = time.monotonic() + 30
        while not sock.exists():
            assert service.poll() is None and time.monotonic() < end, "the service did not start"
            time.sleep(0.02)
        glove = connect_glove(
            ServiceAddress(sock, spawn=False),
            settings=StimulationSettings(profile_intensity_ma=1.0),
        )
        try:
            assert glove.realtime["heartbeat_fifo"] is False
            # It pulses. Keeping the board's 100 ms watchdog under load is what real-time
            # scheduling is for: without it a loaded machine may trip it (failing safe, the
            # glove rearmed by hand), so trips are not counted here.
            for _attempt in range(5):
                if pulses_while_a_cell_is_shown(glove) > 0:
                    break
                glove.rearm()
            else:
                raise AssertionError("the glove never pulsed without real-time scheduling")
            python_threads = glove.request("status")["threads"]
            kernel = threads_of(service.pid)
        finally:
            glove.close()
    finally:
        service.terminate()
        service.wait(20)
    assert {kernel[tid][0] for tid in python_threads.values()} == {os.SCHED_OTHER}
    text = log.read_text()
    assert "glove heartbeat without real-time scheduling (SCHED_FIFO refused" in text
