"""The glove service loads only what it needs: its memory is locked (mlockall), so every module
it imports stays resident for as long as it runs (NumPy alone took over 100 MB)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[4]


def _modules_after(statement: str) -> set[str]:
    out = subprocess.run(
        [sys.executable, "-c", f"{statement}\nimport sys\nprint(' '.join(sys.modules))"],
        cwd=ROOT, capture_output=True, text=True, check=True, timeout=120,
    )  # fmt: skip
    return set(out.stdout.split())


def test_the_glove_service_runs_without_numpy_the_app_or_vision() -> None:
    loaded = _modules_after("import drivers.glove.service")
    assert "drivers.glove.simulator" in loaded and "sqlite3" in loaded  # it did load
    heavy = {m for m in loaded if m.split(".")[0] in {"numpy", "app", "vision", "textual", "cv2"}}
    assert heavy == set()


def test_a_trace_loads_numpy_when_asked_for() -> None:
    loaded = _modules_after(
        "from drivers.glove.simulator import GloveSimulator\n"
        "from drivers.glove.sim_board import trace_summary\n"
        "trace_summary(GloveSimulator(), 0.0, 0.0)"
    )
    assert "numpy" in loaded
