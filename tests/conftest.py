"""Shared test set-up: paths to the team's real data, an isolated home, hardware markers."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# The real test data lives in the repository (tests/data/README.md: sources and licences).
DATA = ROOT / "tests" / "data"
SCANS = DATA / "ocr" / "scans"
PHOTOS = DATA / "ocr" / "photos"


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if os.environ.get("FINGEREYE_HARDWARE") == "1":
        return
    skip = pytest.mark.skip(reason="needs real hardware; set FINGEREYE_HARDWARE=1")
    for item in items:
        if "hardware" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(autouse=True)
def _isolated_home(
    tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch
) -> Path:
    """Every test gets its own FINGEREYE_HOME so no test touches a user's real data."""
    from app import paths

    home = tmp_path_factory.mktemp("fingereye-home")
    monkeypatch.setenv("FINGEREYE_HOME", str(home))
    # A CLI run in-process with --home sets a process-wide override; no test may inherit it.
    monkeypatch.setattr(paths, "_override", None)
    monkeypatch.setenv("OMP_THREAD_LIMIT", "1")
    return home


@pytest.fixture
def fe_home(_isolated_home: Path) -> Path:
    return _isolated_home


@pytest.fixture(scope="session")
def wordscore():  # type: ignore[no-untyped-def]
    from benchmarks import wordscore as ws

    return ws
