"""Following the fingertip camera over every shared scan and photo (see docs/follow.md).

Each page runs in its own process (`fingereye bench follow --page P --json`, pinned to one core,
OMP_THREAD_LIMIT=1) so each page's peak memory is its own. Prints one JSON document.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "ocr"
KEYS = ("hit_rate", "false_word_rate", "median_ms", "p95_ms", "speedup", "peak_rss_mb")


def pages() -> list[Path]:
    return sorted((DATA / "scans").glob("*.tif")) + sorted((DATA / "photos").glob("*.png"))


def run_page(page: Path, wpm: float = 120.0, extra: tuple[str, ...] = ()) -> dict[str, object]:
    env = dict(os.environ, OMP_THREAD_LIMIT="1")
    cmd = [sys.executable, "-m", "app", "bench", "follow", "--page", str(page), "--wpm", str(wpm)]
    proc = subprocess.run(
        [*cmd, *extra, "--json"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=env,
        timeout=3600,
        check=False,
    )
    if proc.returncode != 0:
        return {"page": str(page), "error": proc.stderr.strip().splitlines()[-1:]}
    result: dict[str, object] = json.loads(proc.stdout)
    return result


def main() -> dict[str, object]:
    results = {p.name: run_page(p) for p in pages()}
    ok = {k: v for k, v in results.items() if "error" not in v}
    summary: dict[str, object] = {}
    for group, names in (
        ("scans", [p.name for p in pages() if p.suffix == ".tif"]),
        ("photos", [p.name for p in pages() if p.suffix == ".png"]),
    ):
        rows = [ok[n] for n in names if n in ok]
        if not rows:
            continue
        truth = sum(int(r["words_truth"]) for r in rows)  # type: ignore[call-overload]
        hits = sum(float(r["hit_rate"]) * int(r["words_truth"]) for r in rows)  # type: ignore[arg-type, call-overload]
        emitted = sum(int(r["words_emitted"]) for r in rows)  # type: ignore[call-overload]
        false = sum(float(r["false_word_rate"]) * int(r["words_emitted"]) for r in rows)  # type: ignore[arg-type, call-overload]
        summary[group] = {
            "hit_rate": hits / max(truth, 1),
            "false_word_rate": false / max(emitted, 1),
            "median_ms": float(np.median([float(r["median_ms"]) for r in rows])),  # type: ignore[arg-type]
            "worst_p95_ms": max(float(r["p95_ms"]) for r in rows),  # type: ignore[arg-type]
            "min_speedup": min(float(r["speedup"]) for r in rows),  # type: ignore[arg-type]
            "max_peak_rss_mb": max(float(r["peak_rss_mb"]) for r in rows),  # type: ignore[arg-type]
            "min_speedup_vs_auto": min(float(r["speedup_vs_auto"]) for r in rows),  # type: ignore[arg-type]
            "gate_median_ms": float(np.median([float(r["gate_median_ms"]) for r in rows])),  # type: ignore[arg-type]
            "median_latency_ms": float(np.median([float(r["latency_ms"]) for r in rows])),  # type: ignore[arg-type]
            "median_localisation_error_px": float(
                np.median([float(r["localisation_error_px"]) for r in rows])  # type: ignore[arg-type]
            ),
        }
    return {"wpm": 120, "summary": summary, "pages": results}


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
