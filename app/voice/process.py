"""The command recogniser in a process of its own, so decoding never starves the glove.

pocketsphinx holds Python's interpreter lock while it loads its model and while it decodes an
utterance (measured here: 0.1-0.25 s to load, about 70 ms per utterance). The glove driver's
heartbeat is a Python thread with a 100 ms watchdog window on the board, so in one process a
decode trips the watchdog and stimulation stops with a fault mid-reading (seen in
``tests/functional/test_tui_wiring.py`` before this module existed). Here the decoder runs in a
child process; the parent's listener thread only waits on a pipe, which releases the lock.

The child is a plain ``python -c`` process on one end of a socket pair (wrapped in
multiprocessing's ``Connection`` for its framing), not a ``multiprocessing`` child: that would
start multiprocessing's resource tracker, one more Python process (about 7 MB PSS) beside the
app for the whole run, and it needs the app's stderr, which a full-screen UI has replaced.
"""

from __future__ import annotations

import contextlib
import logging
import os
import socket
import subprocess
import sys
import threading
from multiprocessing.connection import Connection
from pathlib import Path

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


def _child_main(fd: int) -> None:
    """The child's entry (``python -c``): serve on the inherited socket ``fd``."""
    _serve(Connection(fd))


class ProcessRecognizer:
    """Satisfies the listener's use of :class:`CommandRecognizer` (``decode``) from a child."""

    def __init__(self, start_timeout_s: float = START_TIMEOUT_S, start_now: bool = True) -> None:
        """``start_now=False``: the child starts at ``start()`` (or the first decode)."""
        self._lock = threading.Lock()
        self._start_lock = threading.Lock()
        self._process: subprocess.Popen[bytes] | None = None
        self._conn: Connection | None = None
        self._ready = False
        self._start_timeout_s = start_timeout_s
        if start_now:
            self.start()

    def start(self) -> None:
        """Start the child (it loads its model meanwhile); the first decode starts it if this
        was not called. Voice control calls it when it starts listening, after the app's
        first prompt, so the child's start does not compete with the app's."""
        with self._start_lock:
            if self._process is not None:
                return
            # A fresh interpreter (fork + exec): forking a process that runs threads (glove
            # heartbeat, speech) without exec is unsafe.
            ours, theirs = socket.socketpair()
            root = Path(__file__).resolve().parents[2]  # the child imports app as we do
            env = dict(os.environ)
            env["PYTHONPATH"] = os.pathsep.join(p for p in (str(root), env.get("PYTHONPATH")) if p)
            code = f"from app.voice.process import _child_main; _child_main({theirs.fileno()})"
            try:
                self._process = subprocess.Popen(
                    [sys.executable, "-P", "-c", code],  # -P: not the cwd's packages
                    stdin=subprocess.DEVNULL,
                    pass_fds=(theirs.fileno(),),
                    env=env,
                )
            except BaseException:
                ours.close()
                raise
            finally:
                theirs.close()
            self._conn = Connection(ours.detach())

    def _wait_ready(self) -> Connection:
        """The child loads its model while the app starts; the first decode waits for it."""
        self.start()
        conn = self._conn
        assert conn is not None
        if self._ready:
            return conn
        if not conn.poll(self._start_timeout_s):
            raise RuntimeError("the voice recogniser did not start")
        status, detail = conn.recv()
        if status != "ready":
            raise RuntimeError(f"the voice recogniser could not start: {detail}")
        self._ready = True
        return conn

    def decode(self, samples: np.ndarray, answers: bool = False) -> Decision:
        with self._lock:  # the listener may ask twice at once (a speculative decode)
            conn = self._wait_ready()
            conn.send((np.asarray(samples, dtype=np.int16), answers))
            status, result = conn.recv()
        if status != "ok":
            raise RuntimeError(f"voice decoding failed: {result}")
        decision: Decision = result
        return decision

    def close(self) -> None:
        with self._start_lock:
            process, conn = self._process, self._conn
        if process is None or conn is None:
            return
        with contextlib.suppress(OSError, ValueError):
            conn.send(None)
        try:
            process.wait(2.0)
        except subprocess.TimeoutExpired:
            process.terminate()
            with contextlib.suppress(subprocess.TimeoutExpired):
                process.wait(2.0)
        conn.close()
