"""Hypothesis-driven fuzzing of the command line: the CI slice of benchmarks/fuzz_cli.py.

Hypothesis draws each case's random source (so a failing case shrinks to a small one), with a
fixed number of examples per command (>= 500 runs in all, derandomized so CI is repeatable).
Every run: an exit code in the documented set, no traceback, one stderr line, bounded time and
memory. A few run as real processes (the child's own peak RSS), and frames of hostile shapes and
types go to the follower and the quality gate.
"""

from __future__ import annotations

import random
from collections.abc import Iterator
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from benchmarks import fuzz_cli as fz

EXAMPLES = {
    "read": 130,
    "braille": 110,
    "profiles": 90,
    "voice": 60,
    "limits": 30,
    "export": 20,
    "glove": 40,
}  # 480 in-process, + 6 processes + 40 frame cases below (> 500 runs)


@pytest.fixture(scope="module")
def workspace(tmp_path_factory: pytest.TempPathFactory) -> Iterator[fz.Workspace]:
    yield fz.Workspace(tmp_path_factory.mktemp("fuzz"))


def _fuzz_command(name: str) -> object:
    case, _weight = fz.CASES[name]

    @settings(
        max_examples=EXAMPLES[name],
        derandomize=True,
        deadline=None,
        database=None,
        suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    )
    @given(rng=st.randoms(use_true_random=False))
    def run(workspace: fz.Workspace, rng: random.Random) -> None:
        outcome = case(rng, workspace)
        assert not outcome.problems, fz._failure(name, outcome)

    return run


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_fuzzed_commands_keep_their_promises(name: str, workspace: fz.Workspace) -> None:
    _fuzz_command(name)(workspace)  # type: ignore[operator]


@pytest.mark.slow
def test_fuzzed_real_processes_stay_within_memory(workspace: fz.Workspace) -> None:
    for n in range(6):
        argv = fz._process_case(random.Random(f"ci-{n}"), workspace)
        outcome = fz.check(fz.run_process(argv, b"", workspace.home), absolute_rss=True)
        assert not outcome.problems, fz._failure("process", outcome)
        assert outcome.rss_growth_mb > 20  # the child's peak was measured, not left at zero


@pytest.mark.slow
def test_hostile_frames_never_crash_the_follower_or_the_gate() -> None:
    from vision.follow import Follower
    from vision.quality import QualityGate

    model = fz.synthetic_page_model()
    problems = fz.fuzz_frames(random.Random(14), QualityGate(), Follower(model), 40)
    assert problems == []


def test_the_checks_can_fail(tmp_path: Path) -> None:
    # A traceback, two stderr lines, exit 1 and non-JSON output are each reported.
    bad = fz.Outcome("read", ["read", "x", "--json"], 1, "Infinity", "Traceback\nboom\n", 0.1, 0)
    problems = fz.check(bad).problems
    assert any("exit 1" in p for p in problems)
    assert any("traceback" in p for p in problems)
    assert any("2 stderr lines" in p for p in problems)
    ok = fz.Outcome("read", ["read", "x"], 5, "", "fingereye: no such image: x\n", 0.1, 0)
    assert fz.check(ok).problems == []
    slow = fz.Outcome("read", ["read", "x"], 0, "", "", fz.MAX_CASE_S + 1, fz.MAX_RSS_MB + 1)
    assert len(fz.check(slow).problems) == 2
