"""What commands print: one JSON document for --json, plain lines otherwise."""

from __future__ import annotations

import json
import math
import sys
from typing import Any


def emit_json(document: Any) -> None:
    """Print one JSON document on stdout (what tests and benchmarks read).

    Always strict JSON: a value that is not a finite number (a limit stored as Infinity by an
    older version) is written as null, never as ``Infinity`` or ``NaN``, which JSON has not.
    """
    try:
        text = json.dumps(document, ensure_ascii=False, indent=None, allow_nan=False)
    except ValueError:
        text = json.dumps(_finite(document), ensure_ascii=False, indent=None, allow_nan=False)
    sys.stdout.write(text + "\n")
    sys.stdout.flush()


def _finite(value: Any) -> Any:
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


def say(line: str = "") -> None:
    """Print a line for the user on stdout."""
    sys.stdout.write(line + "\n")
    sys.stdout.flush()


def warn(line: str) -> None:
    sys.stderr.write(line + "\n")
    sys.stderr.flush()
