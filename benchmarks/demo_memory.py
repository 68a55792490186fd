"""Peak memory of the whole demo (TUI, vision, presenter, simulated glove, speech, voice).

Starts `fingereye demo` as a user would, in a pseudo-terminal, presses Play, lets it read for a
while, then quits; samples the resident memory of the demo's whole process tree (the voice
decoder, the page's OCR and the glove service run in processes of their own) every 50 ms.
Target (issue 12): the whole tree's peak PSS <= 200 MB, to fit a 512 MB Raspberry Pi beside the
system.

This machine has no microphone, so the voice layer would stay off; the demo is given a
"microphone" that plays real spoken commands from the shared recordings (right, three, back,
two, 3 s of quiet room noise between them) in real time, in always-listening mode, so the
decoder's process loads and decodes while the page is read. What the app said (its
confirmations among them) is taken from the speech log.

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
from typing import Any

from benchmarks._data import DATA

TARGET_MB = 200.0

ROOT = Path(__file__).resolve().parents[1]


COMMANDS = DATA / "speech" / "commands"
SPOKEN = ("right", "three", "back", "two")


def _microphone_wav(path: Path, seconds: float) -> int:
    """Spoken commands, 3 s apart, for ``seconds``: the demo's microphone. Returns how many."""
    import numpy as np

    from drivers.audio_in import SAMPLE_RATE, quiet_room, read_recording, write_recording

    parts, n, total = [], 0, 0.0
    gap = quiet_room(3.0)  # a real microphone hears the room between words, never zeros
    while total < seconds:
        clip = read_recording(sorted((COMMANDS / SPOKEN[n % len(SPOKEN)]).glob("*.wav"))[0])
        parts += [gap, clip]
        total += (len(gap) + len(clip)) / SAMPLE_RATE
        n += 1
    write_recording(path, np.concatenate(parts))
    return n


_KINDS: dict[int, str] = {}


def _kind(p: Any, pid: int, cmd: str) -> str:
    """A short name for one process of the demo's tree (a child's libraries say what it is)."""
    if p.pid == pid:
        return "app"
    if "drivers.glove.service" in cmd:
        return "glove service"
    if "resource_tracker" in cmd:
        return "multiprocessing tracker"
    if "forkserver" in cmd:
        return "multiprocessing forkserver"
    if " -m app " in f" {cmd} ":
        return "starting child"
    known = _KINDS.get(p.pid)
    if known is not None:
        return known
    try:
        maps = Path(f"/proc/{p.pid}/maps").read_text()
    except OSError:
        maps = ""
    if "pocketsphinx" in maps:
        kind = "voice decoder"
    elif "tesseract" in maps or "onnxruntime" in maps:
        kind = "page OCR"
    else:
        return "child (starting)"  # not yet known: asked again at the next sample
    _KINDS[p.pid] = kind
    return kind


def _sample(pid: int) -> dict[str, tuple[float, float]]:
    """(RSS, PSS) in MB of each process of the demo's tree, by a short name.

    RSS counts shared pages (Python, NumPy, libc) once per process, so its sum overstates what
    the processes take together; PSS shares them out and sums to the real figure. A child
    between fork and exec shows its parent's pages as its own RSS: named "starting child".
    """
    import psutil

    out: dict[str, tuple[float, float]] = {}
    with contextlib.suppress(psutil.NoSuchProcess):
        root = psutil.Process(pid)
        for p in [root, *root.children(recursive=True)]:
            with contextlib.suppress(psutil.NoSuchProcess, psutil.AccessDenied):
                name = _kind(p, pid, " ".join(p.cmdline()))
                mem = p.memory_full_info()
                rss, pss = out.get(name, (0.0, 0.0))
                out[name] = (rss + mem.rss / 2**20, pss + getattr(mem, "pss", mem.rss) / 2**20)
    return out


def _heartbeat_gap_ms(log: Path) -> float | None:
    """The simulated glove's longest heartbeat gap, as the app logged it when it closed."""
    import re

    if not log.exists():
        return None
    found = re.findall(r"longest heartbeat gap while armed ([0-9.]+) ms", log.read_text())
    return max(float(x) for x in found) if found else None


def main(read_s: float = 20.0) -> dict[str, object]:
    import pexpect

    from benchmarks._pty import quit_app

    os.environ.setdefault("OMP_THREAD_LIMIT", "1")
    with tempfile.TemporaryDirectory(prefix="fe-demo-mem-") as tmp:
        env = {**os.environ, "FINGEREYE_HOME": tmp, "TERM": "xterm-256color"}
        mic = Path(tmp) / "microphone.wav"
        spoken = _microphone_wav(mic, read_s + 5)
        speech_log = Path(tmp) / "speech.log"
        child = pexpect.spawn(
            sys.executable,
            [
                "-m",
                "app",
                "demo",
                "--always-listening",
                "--microphone-wav",
                str(mic),
                "--speech-log",
                str(speech_log),
            ],
            cwd=str(ROOT),
            env=env,
            dimensions=(40, 100),
            timeout=30,
        )
        peak_rss = peak_pss = 0.0
        samples, t0, pressed = 0, time.monotonic(), False
        peaks: dict[str, float] = {}
        pss_peaks: dict[str, float] = {}
        at_peak: dict[str, float] = {}
        try:
            while time.monotonic() - t0 < read_s + 5:
                with contextlib.suppress(pexpect.TIMEOUT):
                    child.read_nonblocking(65536, timeout=0.05)
                if not pressed and time.monotonic() - t0 > 5:
                    child.send(" ")  # Play: the page is read to the glove and speech
                    pressed = True
                tree = _sample(child.pid)
                peak_rss = max(peak_rss, sum(rss for rss, _ in tree.values()))
                total_pss = sum(pss for _, pss in tree.values())
                if total_pss > peak_pss:
                    peak_pss = total_pss
                    at_peak = {name: round(pss, 1) for name, (_, pss) in tree.items()}
                    at_peak["t_s"] = round(time.monotonic() - t0, 2)
                for name, (rss, pss) in tree.items():
                    peaks[name] = max(peaks.get(name, 0.0), rss)
                    pss_peaks[name] = max(pss_peaks.get(name, 0.0), pss)
                samples += 1
        finally:
            quit_app(child)
        said = speech_log.read_text(encoding="utf-8") if speech_log.exists() else ""
        gap_ms = _heartbeat_gap_ms(Path(tmp) / "logs" / "fingereye.log")
    return {
        "peak_pss_mb": round(peak_pss, 1),
        "peak_rss_sum_mb": round(peak_rss, 1),
        "peak_rss_mb_by_process": {k: round(v, 1) for k, v in sorted(peaks.items())},
        "peak_pss_mb_by_process": {k: round(v, 1) for k, v in sorted(pss_peaks.items())},
        # each process's PSS at the moment the whole tree's was highest
        "pss_mb_at_the_peak": at_peak,
        # the same run's glove margin: the board's 100 ms watchdog against the longest time
        # between the driver's heartbeats while armed, with TUI, speech and voice all running
        "longest_heartbeat_gap_ms": gap_ms,
        "watchdog_ms": 100,
        "commands_played": spoken,
        "speech_log_lines": len(said.splitlines()),
        "speech_log_tail": said.splitlines()[-12:],
        "target_mb": TARGET_MB,
        "meets_target": peak_pss <= TARGET_MB,
        "read_s": read_s,
        "samples": samples,
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "load_average": [round(x, 2) for x in os.getloadavg()],
    }


if __name__ == "__main__":
    print(json.dumps(main(float(sys.argv[1]) if len(sys.argv) > 1 else 20.0), indent=2))
