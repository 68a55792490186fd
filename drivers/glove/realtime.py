"""Real-time scheduling, locked memory and systemd's sd_notify for the glove service.

Each is tried and, where the system refuses it, the service carries on with a logged warning:
the board's watchdog still stops the output if the heartbeat is late.
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
import os
import socket
import sys
import threading
from pathlib import Path

log = logging.getLogger(__name__)

FIFO_PRIORITY = 20  # above ordinary and most kernel threads' default, below the IRQ threads
CLIENT_PRIORITY = 10  # the service's request threads: above ordinary, below the heartbeat
MCL_CURRENT = 1
MCL_FUTURE = 2


def realtime_thread(priority: int = FIFO_PRIORITY, quiet: bool = False, tid: int = 0) -> bool:
    """Put the calling thread (or thread ``tid`` of this process) on SCHED_FIFO; False (and a
    warning) where not allowed."""
    try:
        os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(priority))
    except (OSError, AttributeError) as exc:
        if not quiet:
            log.warning(
                "glove heartbeat without real-time scheduling (SCHED_FIFO refused: %s)", exc
            )
        return False
    if not quiet:
        log.info("glove heartbeat on SCHED_FIFO priority %d", priority)
    return True


def ordinary_thread() -> None:
    """Back to SCHED_OTHER for the calling thread (work that must never delay the heartbeat)."""
    with contextlib.suppress(OSError, AttributeError):  # it was never raised
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))


def lock_memory() -> bool:
    """mlockall(MCL_CURRENT | MCL_FUTURE): no page fault stalls the heartbeat; False if refused."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.mlockall(MCL_CURRENT | MCL_FUTURE) != 0:
            err = ctypes.get_errno()
            log.warning("glove service memory not locked (mlockall: %s)", os.strerror(err))
            return False
    except (OSError, AttributeError) as exc:
        log.warning("glove service memory not locked (%s)", exc)
        return False
    log.info("glove service memory locked")
    return True


def sd_notify(state: str) -> bool:
    """Send ``state`` (e.g. "READY=1", "WATCHDOG=1") to systemd, if it started us with
    ``$NOTIFY_SOCKET``; the protocol is one datagram, so no library is needed."""
    address = os.environ.get("NOTIFY_SOCKET")
    if not address:
        return False
    if address.startswith("@"):
        address = "\0" + address[1:]  # abstract namespace
    try:
        with socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM | socket.SOCK_CLOEXEC) as sock:
            sock.connect(address)
            sock.sendall(state.encode("utf-8"))
    except OSError as exc:
        log.warning("sd_notify %s failed: %s", state, exc)
        return False
    return True


def watchdog_period_s() -> float | None:
    """Half of systemd's ``WatchdogSec=`` (``$WATCHDOG_USEC``), if it is watching this process."""
    usec = os.environ.get("WATCHDOG_USEC")
    pid = os.environ.get("WATCHDOG_PID")
    if not usec or (pid and pid.isdigit() and int(pid) != os.getpid()):
        return None
    try:
        return int(usec) / 2e6
    except ValueError:
        return None


def thread_schedstat() -> tuple[int, int, int] | None:
    """The calling thread's (ns on a CPU, ns runnable but waiting for one, times run), from the
    kernel (``/proc/thread-self/schedstat``); None where there is no such file."""
    try:
        with open("/proc/thread-self/schedstat") as f:
            on_cpu, waiting, runs = f.read().split()[:3]
        return int(on_cpu), int(waiting), int(runs)
    except (OSError, ValueError):
        return None


def other_threads_stacks(depth: int = 4) -> list[str]:
    """Where each other thread of this process stands: "name<file:line:function<..." (the
    innermost frames), for a diagnostic."""
    frames = sys._current_frames()
    me = threading.get_ident()
    out = []
    for thread in threading.enumerate():
        frame = frames.get(thread.ident or 0)
        if frame is None or thread.ident == me:
            continue
        stack: list[str] = []
        while frame is not None and len(stack) < depth:
            code = frame.f_code
            stack.append(f"{Path(code.co_filename).name}:{frame.f_lineno}:{code.co_name}")
            frame = frame.f_back
        out.append("<".join([thread.name, *stack]))
    return out
