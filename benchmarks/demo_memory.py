"""Peak memory of the whole demo (TUI, vision, presenter, simulated glove, speech, voice).

Starts `fingereye demo` as a user would, in a pseudo-terminal, presses Play, lets it read for a
while, then quits; samples the resident memory of the demo's whole process tree (the voice
decoder runs in a child process) every 50 ms. Target: <= 250 MB, to fit a 512 MB Raspberry Pi.

usage: python -m benchmarks.demo_memory [SECONDS]
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
import tempfile
import time
from pathlib import Path

TARGET_MB = 250.0
ROOT = Path(__file__).resolve().parents[1]


def _tree_rss_mb(pid: int) -> float:
    import psutil

    try:
        proc = psutil.Process(pid)
        procs = [proc, *proc.children(recursive=True)]
    except psutil.NoSuchProcess:
        return 0.0
    total = 0
    for p in procs:
        with contextlib.suppress(psutil.NoSuchProcess, psutil.AccessDenied):
            total += p.memory_info().rss
    return total / 2**20


def main(read_s: float = 20.0) -> dict[str, object]:
    import pexpect

    os.environ.setdefault("OMP_THREAD_LIMIT", "1")
    with tempfile.TemporaryDirectory(prefix="fe-demo-mem-") as tmp:
        env = {**os.environ, "FINGEREYE_HOME": tmp, "TERM": "xterm-256color"}
        child = pexpect.spawn(
            sys.executable,
            ["-m", "app", "demo", "--always-listening"],
            cwd=str(ROOT),
            env=env,
            dimensions=(40, 100),
            timeout=30,
        )
        peak, samples, t0, pressed = 0.0, 0, time.monotonic(), False
        try:
            while time.monotonic() - t0 < read_s + 5:
                with contextlib.suppress(pexpect.TIMEOUT):
                    child.read_nonblocking(65536, timeout=0.05)
                if not pressed and time.monotonic() - t0 > 5:
                    child.send(" ")  # Play: the page is read to the glove and speech
                    pressed = True
                peak = max(peak, _tree_rss_mb(child.pid))
                samples += 1
        finally:
            child.sendcontrol("q")
            try:
                child.expect(pexpect.EOF, timeout=10)
            except pexpect.TIMEOUT:
                child.terminate(force=True)
            child.close()
    return {
        "peak_rss_mb": round(peak, 1),
        "target_mb": TARGET_MB,
        "meets_target": peak <= TARGET_MB,
        "read_s": read_s,
        "samples": samples,
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "load_average": [round(x, 2) for x in os.getloadavg()],
    }


if __name__ == "__main__":
    print(json.dumps(main(float(sys.argv[1]) if len(sys.argv) > 1 else 20.0), indent=2))
