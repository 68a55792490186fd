"""CLI conventions every command follows."""

from __future__ import annotations

import re

from tests.cli_helpers import fingereye


def test_version_and_help() -> None:
    run = fingereye("--version")
    assert run.code == 0 and re.match(r"fingereye \d+\.\d+", run.out)
    help_run = fingereye("--help")
    assert help_run.code == 0
    for command in ("read", "demo", "doctor"):
        assert command in help_run.out
        assert fingereye(command, "--help").code == 0


def test_usage_errors_exit_2_without_traceback() -> None:
    run = fingereye("read")
    assert run.code == 2
    assert "Traceback" not in run.err
    assert fingereye("no-such-command").code == 2
    assert fingereye().code == 2


def test_out_of_range_values_are_bad_input() -> None:
    run = fingereye("demo", "--headless", "--wpm", "5000")
    assert run.code == 5
    assert "wpm" in run.err and "Traceback" not in run.err


def test_doctor_is_ready_here() -> None:
    run = fingereye("doctor", "--json")
    doc = run.json()
    assert run.code == 0, [c for c in doc["checks"] if c["status"] == "missing"]
    names = {c["name"] for c in doc["checks"]}
    assert {"tesseract", "liblouis", "braille tables", "espeak-ng", "pocketsphinx"} <= names
    assert doc["ready"] is True
    for check in doc["checks"]:
        assert check["status"] in {"ok", "missing", "optional"}


def test_logs_go_to_a_file_not_the_terminal(fe_home) -> None:  # type: ignore[no-untyped-def]
    run = fingereye("doctor")
    assert "INFO" not in run.out + run.err
    assert (fe_home / "logs").is_dir()
