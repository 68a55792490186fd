"""SIGKILL `fingereye demo --headless` at random moments: no word felt or heard without a session.

Each run starts the real demo in its own home, kills it with SIGKILL at a random moment from
0.2 s after start, then opens the database as the next start of the program would. A run is
"missing" when the demo had shown a word (its stdout line comes after the word reached the glove)
and the database holds no session row for it. Target: 0 missing over 100 kills.

usage: python -m benchmarks.demo_sigkill [KILLS]   (FINGEREYE_KILLS also sets the count)
"""

from __future__ import annotations

import json
import os
import random
import signal
import sqlite3
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
FIRST_KILL_S = 0.2
# The window ends this long after the first word of an unkilled run (startup varies with load:
# 0.8-2.6 s on a quiet machine, over 3 s with the machine shared).
AFTER_FIRST_WORD_S = 2.0


def _sessions(db: Path) -> int | None:
    """Session rows in a database a SIGKILL left behind (None: no database file at all)."""
    if not db.exists():
        return None
    conn = sqlite3.connect(db)
    try:
        return int(conn.execute("SELECT count(*) FROM sessions").fetchone()[0])
    except sqlite3.OperationalError:  # created but the schema not yet committed
        return 0
    finally:
        conn.close()


def kill_once(
    home: Path, after_s: float, speech: bool = True, after_first_word: bool = False
) -> dict[str, Any]:
    """One demo killed ``after_s`` seconds after its start (or after its first word is shown,
    with ``after_first_word``); what it had shown and saved."""
    args = [sys.executable, "-m", "app", "--home", str(home), "demo", "--headless"]
    if not speech:
        args.append("--no-speech")
    env = {**os.environ, "FINGEREYE_HOME": str(home), "PYTHONUNBUFFERED": "1"}
    t0 = time.monotonic()
    proc = subprocess.Popen(
        args, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL,
        env=env, cwd=ROOT,
    )  # fmt: skip
    shown: list[str] = []

    first_word_s: list[float] = []
    first_word = threading.Event()

    def read() -> None:
        assert proc.stdout is not None
        for raw in proc.stdout:
            if not first_word_s:
                first_word_s.append(time.monotonic() - t0)
                first_word.set()
            shown.append(raw.decode("utf-8", "replace"))

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    if after_first_word:  # however loaded the machine, right after the first word
        first_word.wait(120)
        time.sleep(after_s)
    else:
        time.sleep(max(0.0, t0 + after_s - time.monotonic()))
    killed_at = time.monotonic() - t0
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    reader.join(5)
    words = sum(1 for line in shown if "  " in line)  # "⠠⠹  This": one line per word
    sessions = _sessions(home / "data" / "fingereye.sqlite3")
    return {
        "killed_at_s": round(killed_at, 3),
        "words_shown": words,
        "sessions": sessions,
        "missing": words > 0 and not sessions,
        "exit": proc.returncode,
        "first_word_s": round(first_word_s[0], 3) if first_word_s else None,
    }


def run_kills(
    kills: int, seed: int = 14, speech: bool = True, near_first_word: int = 0
) -> dict[str, Any]:
    """``kills`` at uniform moments from 0.2 s, then ``near_first_word`` within 0.3 s after the
    demo showed its first word (the moment a session row used to be missing)."""
    rng = random.Random(seed)
    runs = []
    with tempfile.TemporaryDirectory(prefix="fe-sigkill-") as tmp:
        # One run left to show words first: when does the first word come on this machine now?
        probe = kill_once(Path(tmp) / "probe", 12.0, speech)
        first = probe["first_word_s"] or 6.0
        last_kill_s = first + AFTER_FIRST_WORD_S
        for n in range(kills):
            home = Path(tmp) / f"home{n}"
            runs.append(kill_once(home, rng.uniform(FIRST_KILL_S, last_kill_s), speech))
        for n in range(near_first_word):
            home = Path(tmp) / f"near{n}"
            runs.append(kill_once(home, rng.uniform(0.0, 0.3), speech, after_first_word=True))
    after_words = [r for r in runs if r["words_shown"]]
    return {
        "kills": len(runs),
        "kill_window_s": [FIRST_KILL_S, round(last_kill_s, 2)],
        "probe_first_word_s": probe["first_word_s"],
        "kills_after_a_word": len(after_words),
        "missing_sessions": sum(1 for r in runs if r["missing"]),
        "no_database": sum(1 for r in after_words if r["sessions"] is None),
        "first_word_shown_by_s": min((r["killed_at_s"] for r in after_words), default=None),
        "load": Path("/proc/loadavg").read_text().split()[:3],
        "missing_runs": [r for r in runs if r["missing"]],
    }


def main(kills: int | None = None) -> dict[str, Any]:
    kills = kills or int(os.environ.get("FINGEREYE_KILLS", "100"))
    return run_kills(kills)


if __name__ == "__main__":
    print(json.dumps(main(int(sys.argv[1]) if len(sys.argv) > 1 else None), indent=2))
