"""SIGKILL of `fingereye demo --headless`: a word shown means its session row is on disk.

The CI slice of benchmarks/demo_sigkill.py (100 kills there): real processes killed at random
moments and within 0.3 s after the first word was shown, where 10 of 70 kills found no session
row before.
"""

from __future__ import annotations

import pytest

from benchmarks.demo_sigkill import run_kills


@pytest.mark.slow
def test_no_session_is_missing_after_sigkills() -> None:
    result = run_kills(kills=4, seed=1, near_first_word=6)
    assert result["missing_sessions"] == 0, result["missing_runs"]
    # The check must have had something to check: most kills came after a word was shown.
    assert result["kills_after_a_word"] >= 6, result  # the six right after the first word
