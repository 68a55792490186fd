"""Where the benchmarks find the real test data: in the repository (tests/data/README.md)."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
SCANS = DATA / "ocr" / "scans"
PHOTOS = DATA / "ocr" / "photos"
COMMANDS = DATA / "speech" / "commands"
# Truth we transcribed ourselves for pages whose source gives none.
OWN_TRUTH = ROOT / "benchmarks" / "data"
