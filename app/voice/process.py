"""The command recogniser in a process of its own, so decoding never starves the glove.

pocketsphinx holds Python's interpreter lock while it loads its model and while it decodes an
utterance (measured here: 0.1-0.25 s to load, about 70 ms per utterance). The glove driver's
heartbeat is a Python thread with a 100 ms watchdog window on the board, so in one process a
decode trips the watchdog and stimulation stops with a fault mid-reading (seen in
``tests/functional/test_tui_wiring.py`` before this module existed). Here the decoder runs in a
child process; the parent's listener thread only waits on a pipe, which releases the lock.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing as mp
import threading
from multiprocessing.connection import Connection

import numpy as np

from app.voice.recognizer import CommandRecognizer, Decision

log = logging.getLogger(__name__)

START_TIMEOUT_S = 30.0


def _serve(conn: Connection) -> None:
    """The child: one recogniser, one utterance at a time, until the pipe closes."""
    try:
        recognizer = CommandRecognizer()
    except Exception as exc:  # tell the parent why, rather than dying silently
        conn.send(("error", str(exc)))
        return
    conn.send(("ready", None))
    while True:
        try:
            request = conn.recv()
        except (EOFError, OSError):
            return
        if request is None:
            return
        samples, answers = request
        try:
            conn.send(("ok", recognizer.decode(samples, answers)))
        except Exception as exc:  # one bad utterance must not end voice control
            conn.send(("error", str(exc)))


class ProcessRecognizer:
    """Satisfies the listener's use of :class:`CommandRecognizer` (``decode``) from a child."""

    def __init__(self, start_timeout_s: float = START_TIMEOUT_S) -> None:
        # "spawn": forking a process that runs threads (glove heartbeat, speech) is unsafe.
        ctx = mp.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._process = ctx.Process(
            target=_serve, args=(child,), name="fingereye-voice", daemon=True
        )
        self._process.start()
        child.close()
        self._lock = threading.Lock()
        self._ready = False
        self._start_timeout_s = start_timeout_s

    def _wait_ready(self) -> None:
        """The child loads its model while the app starts; the first decode waits for it."""
        if self._ready:
            return
        if not self._conn.poll(self._start_timeout_s):
            raise RuntimeError("the voice recogniser did not start")
        status, detail = self._conn.recv()
        if status != "ready":
            raise RuntimeError(f"the voice recogniser could not start: {detail}")
        self._ready = True

    def decode(self, samples: np.ndarray, answers: bool = False) -> Decision:
        with self._lock:  # the listener may ask twice at once (a speculative decode)
            self._wait_ready()
            self._conn.send((np.asarray(samples, dtype=np.int16), answers))
            status, result = self._conn.recv()
        if status != "ok":
            raise RuntimeError(f"voice decoding failed: {result}")
        decision: Decision = result
        return decision

    def close(self) -> None:
        with contextlib.suppress(OSError, ValueError):
            self._conn.send(None)
        self._process.join(2.0)
        if self._process.is_alive():
            self._process.terminate()
            self._process.join(2.0)
        self._conn.close()
