"""The benchmark's means and ratios are computed from the runs, not hard-coded."""

from __future__ import annotations

from benchmarks.ptz import summarise


def _run(page: str, light: str, ours: float, stitch: float, ours_ms: float) -> dict:  # type: ignore[type-arg]
    return {
        "page": page,
        "lighting": light,
        "ours": {"accuracy": ours, "recall": ours, "time_ms": ours_ms},
        "zoom0_tesseract": {"accuracy": 0.0, "recall": 0.0, "time_ms": 10.0},
        "stitching": {"accuracy": stitch, "recall": stitch, "time_ms": 1000.0},
    }


def test_means_per_page_and_overall_and_the_time_ratio() -> None:
    runs = [
        _run("a", "even", 1.0, 0.5, 100.0),
        _run("a", "dim", 0.8, 0.9, 300.0),
        _run("b", "even", 0.6, 0.2, 500.0),
    ]
    s = summarise(runs)
    a = s["per_page"]["a"]
    assert a["ours"]["accuracy"] == 0.9 and a["stitching"]["accuracy"] == 0.7
    assert a["stitch_time_over_ours"] == 5.0 and a["ours_not_below_stitching"] is True
    assert s["per_page"]["b"]["ours_not_below_stitching"] is True
    assert s["overall"]["ours"]["accuracy"] == 0.8
    assert s["overall"]["stitch_time_over_ours"] == 3.33


def test_the_time_ratio_over_the_runs_the_stitcher_completed() -> None:
    runs = [_run("a", "even", 1.0, 0.5, 100.0), _run("a", "dim", 1.0, 0.0, 400.0)]
    runs[1]["stitching"].update({"status": -1, "time_ms": 50.0})  # failed early
    s = summarise(runs)["overall"]
    assert s["stitch_time_over_ours"] == round(525.0 / 250.0, 2)
    assert s["stitched_runs"] == 1
    assert s["stitch_time_over_ours_when_stitched"] == 10.0


def test_precision_counts_every_word_read_that_is_not_on_the_page() -> None:
    from benchmarks import wordscore
    from benchmarks.ptz import precision

    assert precision(wordscore, "the cat sat", "The cat sat.") == 1.0
    assert precision(wordscore, "the cat sat", "the cat sat on foor") == 0.6
    assert precision(wordscore, "the cat", "") == 1.0  # nothing read: nothing wrong said
