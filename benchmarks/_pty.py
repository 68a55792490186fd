"""The app in a pseudo-terminal, as a user starts it: shared by the TUI benchmarks."""

from __future__ import annotations

import pexpect


def quit_app(child: pexpect.spawn) -> None:
    """Control+Q, as a user quits; a child that does not end within 10 s is killed."""
    child.sendcontrol("q")
    try:
        child.expect(pexpect.EOF, timeout=10)
    except pexpect.TIMEOUT:
        child.terminate(force=True)
    child.close()
