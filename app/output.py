"""What commands print: one JSON document for --json, plain lines otherwise."""

from __future__ import annotations

import json
import math
import os
import stat
import sys
from pathlib import Path
from typing import Any

from app.errors import BadInput
from drivers.files import shown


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


def writable_target(path: str | os.PathLike[str]) -> Path:
    """An output path that is new or a regular file (never a device, FIFO, link or folder)."""
    out = Path(path)
    name = shown(out)
    try:
        st = os.lstat(out)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise BadInput(f"cannot write {name}: {exc.strerror or exc}") from None
    if st is not None and not stat.S_ISREG(st.st_mode):
        kind = "a link" if stat.S_ISLNK(st.st_mode) else "a folder" if stat.S_ISDIR(
            st.st_mode) else "not a regular file"  # fmt: skip
        raise BadInput(f"{name} is {kind}: only a new path or a regular file is written")
    try:
        parent_ok = out.parent.is_dir()
    except OSError:
        parent_ok = False
    if not parent_ok:
        raise BadInput(f"cannot write {name}: no folder {shown(out.parent)}")
    return out
