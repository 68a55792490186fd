"""The layers point one way, and the layout shows it.

- ``drivers/``, ``vision/`` and ``profiles/`` never import ``app/`` or Textual;
- no module of ``app/`` outside ``app/tui/`` imports Textual (the core runs without the TUI);
- ``app/tui/`` holds only Textual code (each of its modules uses Textual; the application layer
  lives in ``app/reading/``, ``app/plain/``, ``app/voice/``).

Checked twice: statically on every import statement (including imports inside functions, which
run later), and by importing every core module in a fresh interpreter. Both checks are shown to
fail on a planted bad import.
"""

from __future__ import annotations

import ast
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CORE = ("drivers", "vision", "profiles")


def _imports(path: Path) -> list[str]:
    """Every module name an import statement in ``path`` names (absolute imports)."""
    names: list[str] = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            names.extend(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.append(node.module)
    return names


def _is(name: str, package: str) -> bool:
    return name == package or name.startswith(package + ".")


def layering_violations(root: Path) -> list[str]:
    """What breaks the layering rules under ``root``, one line each (empty: none)."""
    found: list[str] = []
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root)
        top = rel.parts[0]
        if top not in (*CORE, "app"):
            continue
        names = _imports(path)
        in_tui = rel.parts[:2] == ("app", "tui")
        for name in names:
            if top in CORE and (_is(name, "app") or _is(name, "textual")):
                found.append(f"{rel}: a core module imports {name}")
            elif top == "app" and not in_tui and _is(name, "textual"):
                found.append(f"{rel}: imports {name} outside app/tui")
        if in_tui and path.name != "__init__.py" and not any(_is(n, "textual") for n in names):
            found.append(f"{rel}: in app/tui but not Textual code (move it out of app/tui)")
    return found


def test_the_layers_point_one_way() -> None:
    assert layering_violations(ROOT) == []


def test_the_static_check_fails_on_planted_bad_imports(tmp_path: Path) -> None:
    (tmp_path / "drivers").mkdir()
    (tmp_path / "drivers" / "camera.py").write_text(
        "def later():\n    from app.reading import engine\n"
    )
    (tmp_path / "app" / "reading").mkdir(parents=True)
    (tmp_path / "app" / "reading" / "engine.py").write_text("import textual.app\n")
    (tmp_path / "app" / "tui").mkdir()
    (tmp_path / "app" / "tui" / "__init__.py").write_text("")
    (tmp_path / "app" / "tui" / "backend.py").write_text("import threading\n")
    (tmp_path / "app" / "tui" / "screen.py").write_text("from textual.screen import Screen\n")
    (tmp_path / "vision").mkdir()
    (tmp_path / "vision" / "ok.py").write_text("import numpy\nfrom drivers import camera\n")
    assert layering_violations(tmp_path) == [
        "app/reading/engine.py: imports textual.app outside app/tui",
        "app/tui/backend.py: in app/tui but not Textual code (move it out of app/tui)",
        "drivers/camera.py: a core module imports app.reading",
    ]


def _modules(package: str) -> list[str]:
    names = [package]
    for info in pkgutil.walk_packages([str(ROOT / package)], prefix=package + "."):
        names.append(info.name)
    return names


def _pulled_in(modules: list[str], cwd: Path) -> str:
    code = (
        "import importlib, sys\n"
        f"for m in {modules!r}:\n"
        "    importlib.import_module(m)\n"
        "bad = sorted(n for n in sys.modules if n == 'app' or n.startswith(('app.', 'textual')))\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=cwd, check=True
    )
    return out.stdout.strip()


@pytest.mark.parametrize("package", CORE)
def test_core_package_imports_neither_app_nor_textual(package: str) -> None:
    modules = _modules(package)
    assert len(modules) > 1, f"{package} has no modules to check"
    assert _pulled_in(modules, ROOT) == "", f"{package} pulled in app or Textual"


def test_the_import_check_fails_on_a_planted_bad_import(tmp_path: Path) -> None:
    # A core module that imports the app at import time shows up in the fresh interpreter.
    (tmp_path / "planted_core.py").write_text("import app.errors\n")
    code_root = tmp_path
    (code_root / "app").symlink_to(ROOT / "app")
    assert "app.errors" in _pulled_in(["planted_core"], code_root).split(",")
