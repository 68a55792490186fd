"""The command line imports only the command typed (a faster start), and parses as before."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from app.cli import build_parser, command_in, main

ROOT = Path(__file__).resolve().parents[3]


def _subcommands(parser: object) -> set[str]:
    actions = getattr(parser, "_subparsers")._group_actions  # noqa: B009
    return set(actions[0].choices)


def test_the_command_is_found_past_the_global_options() -> None:
    assert command_in(["--home", "/tmp/x", "--verbose", "demo", "--headless"]) == "demo"
    assert command_in(["demo"]) == "demo"
    assert command_in(["--help", "demo"]) is None
    assert command_in(["--version"]) is None
    assert command_in([]) is None


def test_only_the_typed_command_is_registered_and_it_parses_as_with_all() -> None:
    one, every = build_parser("demo"), build_parser()
    assert _subcommands(one) == {"demo"}
    assert {"demo", "read", "follow", "glove", "sessions", "tui"} <= _subcommands(every)
    argv = ["demo", "--headless", "--seconds", "3", "--wpm", "80"]
    assert vars(one.parse_args(argv)) == vars(every.parse_args(argv))


def test_an_unknown_command_is_a_usage_error_naming_every_command(
    capsys: pytest.CaptureFixture[str],
) -> None:
    with pytest.raises(SystemExit) as stop:
        main(["nosuch"])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'nosuch'" in err and "'follow'" in err and "'sessions'" in err


def test_parsing_demo_imports_no_ocr_follower_or_ptz() -> None:
    code = (
        "import sys\nfrom app.cli import build_parser\nbuild_parser('demo')\n"
        "print(' '.join(sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True,
        timeout=120,
    )  # fmt: skip
    loaded = set(out.stdout.split())
    assert "app.commands.demo" in loaded
    assert not loaded & {"cv2", "vision.page_model", "app.commands.follow", "vision.ptz.pipeline"}
