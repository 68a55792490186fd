"""The PTZ rapid-OCR figures (the paper's Fig. 10 and 11): word accuracy and run time of our
pipeline, Tesseract on the zoom-0 image and OpenCV stitching, on the dev pages.

usage: python -m benchmarks.ptz [--lighting all] [--pages ...] [--layout fitted|grid]
(prints one JSON document).
The default (every dev page, even light) takes about a minute; ``--lighting all`` the six.
"""

from __future__ import annotations

import argparse
import json
import sys

from app.bench.ptz import bench
from vision.ptz.calibrate import LAYOUTS


def main(argv: list[str] | None = None) -> dict[str, object]:
    p = argparse.ArgumentParser(prog="python -m benchmarks.ptz")
    p.add_argument("--pages", nargs="+")
    p.add_argument("--lighting", nargs="+", default=["even"])
    p.add_argument("--no-stitch", action="store_true")
    p.add_argument("--compare-engines", action="store_true")
    p.add_argument("--layout", choices=LAYOUTS, default="fitted")
    args = p.parse_args(argv or [])
    return bench(args.pages, args.lighting, not args.no_stitch, args.compare_engines, args.layout)


if __name__ == "__main__":
    print(json.dumps(main(sys.argv[1:]), indent=2))
