"""What commands print: one JSON document for --json, plain lines otherwise."""

from __future__ import annotations

import json
import sys
from typing import Any


def emit_json(document: Any) -> None:
    """Print one JSON document on stdout (what tests and benchmarks read)."""
    sys.stdout.write(json.dumps(document, ensure_ascii=False, indent=None) + "\n")
    sys.stdout.flush()


def say(line: str = "") -> None:
    """Print a line for the user on stdout."""
    sys.stdout.write(line + "\n")
    sys.stdout.flush()


def warn(line: str) -> None:
    sys.stderr.write(line + "\n")
    sys.stderr.flush()
