"""Run every benchmark (or those named) and print one JSON document of their figures.

usage: python -m benchmarks [NAME ...]
"""

from __future__ import annotations

import importlib
import json
import os
import pkgutil
import platform
import sys
import time
from pathlib import Path

# Modules of benchmarks/ that are tools, not benchmarks (the team's word scorer, kept verbatim).
LIBRARIES = frozenset({"wordscore"})


def machine() -> dict[str, object]:
    return {
        "machine": platform.machine(),
        "processor": platform.processor() or platform.machine(),
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "date": time.strftime("%Y-%m-%d"),
    }


def main(argv: list[str]) -> int:
    os.environ.setdefault("OMP_THREAD_LIMIT", "1")
    here = Path(__file__).parent
    names = argv or sorted(
        m.name
        for m in pkgutil.iter_modules([str(here)])
        if not m.name.startswith("_") and m.name not in LIBRARIES
    )
    results: dict[str, object] = {"machine": machine()}
    for name in names:
        module = importlib.import_module(f"benchmarks.{name}")
        results[name] = module.main()
    print(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
