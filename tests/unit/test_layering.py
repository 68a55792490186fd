"""drivers/, vision/ and profiles/ never import app/ or Textual."""

from __future__ import annotations

import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CORE = ("drivers", "vision", "profiles")


def _modules(package: str) -> list[str]:
    names = [package]
    for info in pkgutil.walk_packages([str(ROOT / package)], prefix=package + "."):
        names.append(info.name)
    return names


@pytest.mark.parametrize("package", CORE)
def test_core_package_imports_neither_app_nor_textual(package: str) -> None:
    modules = _modules(package)
    assert len(modules) > 1, f"{package} has no modules to check"
    code = (
        "import importlib, sys\n"
        f"for m in {modules!r}:\n"
        "    importlib.import_module(m)\n"
        "bad = sorted(n for n in sys.modules if n == 'app' or n.startswith(('app.', 'textual')))\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True
    )
    assert out.stdout.strip() == "", f"{package} pulled in: {out.stdout.strip()}"


def test_the_contract_check_catches_a_violation(tmp_path: Path) -> None:
    # The check above must be able to fail: a module importing app shows up in sys.modules.
    code = "import sys, app.errors; print('app' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert out.stdout.strip() == "True"
