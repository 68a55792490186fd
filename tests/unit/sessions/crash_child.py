"""A process that logs a reading session until it is killed (used by the crash test).

usage: python -m tests.unit.sessions.crash_child DB RUN_ID [SECONDS_PER_WORD]
Prints "ready" and then "SEQ T_UNIX_S" after each word it has handed to the log.
"""

from __future__ import annotations

import sys
import time

from app.sessions.events import ElectrodeSummary, SessionStart, WordPresented
from app.sessions.writer import SessionLog


def main() -> None:
    db, run = sys.argv[1], sys.argv[2]
    period_s = float(sys.argv[3]) if len(sys.argv) > 3 else 0.1
    log = SessionLog(db)
    session = log.start(SessionStart(f"crash-{run}", "simulated-glove", {"run": run}, "braille"))
    print("ready", flush=True)
    seq = 0
    while True:
        t = time.time()
        session.record(WordPresented(f"{run}:{seq}", (1, 3, 5), t_unix_s=t))
        if seq % 10 == 0:
            for electrode in range(1, 7):
                session.record(ElectrodeSummary(electrode, 1.5, 2.0, 80.0, 40.0, t_unix_s=t))
        print(seq, repr(t), flush=True)
        seq += 1
        time.sleep(period_s)  # 10 words a second by default, as a fast braille reader


if __name__ == "__main__":
    main()
