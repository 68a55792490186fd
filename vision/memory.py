"""Giving freed memory back to the system, and measuring a process's peak (Linux, glibc).

ONNX Runtime, OpenCV and numpy free their large buffers, but glibc keeps the freed pages in its
heap: after one page read with RapidOCR the resident size stayed 100-250 MB above what the
process holds (measured in docs/ocr.md), and the next page's peak starts from there.
``malloc_trim(0)`` returns those pages; it takes a few milliseconds.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
from pathlib import Path


@functools.lru_cache(maxsize=1)
def _libc() -> ctypes.CDLL | None:
    name = ctypes.util.find_library("c")
    if name is None:
        return None
    try:
        lib = ctypes.CDLL(name)
    except OSError:
        return None
    return lib if hasattr(lib, "malloc_trim") else None  # musl and others have none


def trim_heap() -> bool:
    """Return the heap's free pages to the system (glibc's ``malloc_trim``); False if absent."""
    lib = _libc()
    if lib is None:
        return False
    lib.malloc_trim(0)
    return True


def _status_kb(field: str) -> int | None:
    try:
        text = Path("/proc/self/status").read_text()
    except OSError:
        return None
    for line in text.splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1])
    return None


def peak_rss_mb() -> float | None:
    """This process's peak resident size since it started or since :func:`reset_peak_rss`."""
    kb = _status_kb("VmHWM")
    return None if kb is None else kb / 1024


def rss_mb() -> float | None:
    """This process's resident size now."""
    kb = _status_kb("VmRSS")
    return None if kb is None else kb / 1024


def reset_peak_rss() -> bool:
    """Start :func:`peak_rss_mb` again from the current size (Linux ``clear_refs``)."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
    except OSError:
        return False
    return True
