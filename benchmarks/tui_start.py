"""TUI start -> first spoken prompt (target <= 1.5 s).

Starts `fingereye tui` as a user would, in a pseudo-terminal, with the real speech path (espeak-ng
rendered to audio and handed to the sound card, or to the null sink where there is none), and
times from launching the process to the moment the first prompt's audio starts playing (the
speech log's timestamp is taken when ``speak()`` returns, i.e. when playback has begun; the
monotonic clock is shared by the processes on Linux).

usage: python -m benchmarks.tui_start [RUNS]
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

TARGET_S = 1.5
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


def one_start(timeout_s: float = 30.0) -> tuple[float, str]:
    import pexpect

    from benchmarks._pty import quit_app

    with tempfile.TemporaryDirectory(prefix="fe-tui-start-") as tmp:
        log = Path(tmp) / "speech.jsonl"
        env = {**os.environ, "FINGEREYE_HOME": tmp, "TERM": "xterm-256color"}
        t0 = time.monotonic()
        child = pexpect.spawn(
            sys.executable,
            ["-m", "app", "tui", "--speech-log", str(log)],
            cwd=str(ROOT),
            env=env,
            dimensions=(40, 100),
            timeout=timeout_s,
        )
        try:
            while not (first := _first_utterance(log)):
                if time.monotonic() - t0 > timeout_s:
                    raise RuntimeError("the TUI never spoke")
                # Keep the pty drained so the app never blocks writing its first frame.
                with contextlib.suppress(pexpect.TIMEOUT):
                    child.read_nonblocking(65536, timeout=0.005)
        finally:
            quit_app(child)
    return float(first["t_s"]) - t0, str(first["text"])


def main(runs: int = 5) -> dict[str, object]:
    os.environ.setdefault("OMP_THREAD_LIMIT", "1")
    one_start()  # warm the page cache so every timed run starts alike
    times, prompt = [], ""
    for _ in range(runs):
        seconds, prompt = one_start()
        times.append(seconds)
    from drivers.audio_out import SounddevicePlayer

    return {
        "runs": runs,
        "median_s": round(statistics.median(times), 3),
        "min_s": round(min(times), 3),
        "max_s": round(max(times), 3),
        "target_s": TARGET_S,
        "meets_target": statistics.median(times) <= TARGET_S,
        "first_prompt": prompt,
        "audio": "sound card" if SounddevicePlayer.check() else "null sink",
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "load_average": [round(x, 2) for x in os.getloadavg()],
    }


if __name__ == "__main__":
    print(json.dumps(main(int(sys.argv[1]) if len(sys.argv) > 1 else 5), indent=2))
