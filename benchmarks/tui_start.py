"""`fingereye demo` start -> first spoken prompt (issue 12: median <= 1.0 s on a quiet machine).

Starts `fingereye demo` (or `tui`) as a user would, in a pseudo-terminal, with the real speech
path (espeak-ng rendered to audio and handed to the sound card, or to the null sink where there
is none), and times from launching the process to the moment the first prompt's audio starts
playing (the speech log's timestamp is taken when ``speak()`` returns, i.e. when playback has
begun; the monotonic clock is shared by the processes on Linux). The app process's own CPU time
(user + system) when the prompt is heard is reported too: unlike the wall time, it hardly
depends on what else the machine runs.

usage: python -m benchmarks.tui_start [RUNS] [demo|tui]
"""

from __future__ import annotations

import contextlib
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

TARGET_S = 1.0
ROOT = Path(__file__).resolve().parents[1]


def _first_utterance(log: Path) -> dict[str, object] | None:
    """The first thing said (the log also records where speech was cut: no text)."""
    if not log.exists():
        return None
    for line in log.read_text(encoding="utf-8").splitlines():
        with contextlib.suppress(ValueError):
            entry = json.loads(line)
            if "text" in entry:
                return dict(entry)
    return None


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of a process so far (its own, not its children's)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def one_start(timeout_s: float = 30.0, command: str = "demo") -> tuple[float, float, str]:
    import pexpect

    from benchmarks._pty import quit_app

    with tempfile.TemporaryDirectory(prefix="fe-tui-start-") as tmp:
        log = Path(tmp) / "speech.jsonl"
        env = {**os.environ, "FINGEREYE_HOME": tmp, "TERM": "xterm-256color"}
        t0 = time.monotonic()
        child = pexpect.spawn(
            sys.executable,
            ["-m", "app", command, "--speech-log", str(log)],
            cwd=str(ROOT),
            env=env,
            dimensions=(40, 100),
            timeout=timeout_s,
        )
        cpu_s = 0.0
        try:
            while not (first := _first_utterance(log)):
                if time.monotonic() - t0 > timeout_s:
                    raise RuntimeError("the TUI never spoke")
                # Keep the pty drained so the app never blocks writing its first frame.
                with contextlib.suppress(pexpect.TIMEOUT):
                    child.read_nonblocking(65536, timeout=0.005)
            cpu_s = _cpu_s(child.pid)
        finally:
            quit_app(child)
    return float(first["t_s"]) - t0, cpu_s, str(first["text"])


def main(runs: int = 5, command: str = "demo") -> dict[str, object]:
    os.environ.setdefault("OMP_THREAD_LIMIT", "1")
    load_before = [round(x, 2) for x in os.getloadavg()]
    one_start(command=command)  # warm the page cache so every timed run starts alike
    times, cpus, prompt = [], [], ""
    for _ in range(runs):
        seconds, cpu_s, prompt = one_start(command=command)
        times.append(seconds)
        cpus.append(cpu_s)
    from drivers.audio_out import SounddevicePlayer

    return {
        "command": f"fingereye {command}",
        "runs": runs,
        "median_s": round(statistics.median(times), 3),
        "min_s": round(min(times), 3),
        "max_s": round(max(times), 3),
        "target_s": TARGET_S,
        "meets_target": statistics.median(times) <= TARGET_S,
        # the app's own CPU time when the prompt was heard (at the first poll after it)
        "app_cpu_median_s": round(statistics.median(cpus), 3),
        "app_cpu_min_s": round(min(cpus), 3),
        "app_cpu_max_s": round(max(cpus), 3),
        "first_prompt": prompt,
        "audio": "sound card" if SounddevicePlayer.check() else "null sink",
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "load_average_before": load_before,
        "load_average": [round(x, 2) for x in os.getloadavg()],
    }


if __name__ == "__main__":
    argv = sys.argv[1:]
    print(
        json.dumps(
            main(int(argv[0]) if argv else 5, argv[1] if len(argv) > 1 else "demo"), indent=2
        )
    )
