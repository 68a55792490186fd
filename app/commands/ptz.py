"""`fingereye ptz calibrate|read`: the paper's PTZ rapid-OCR method, real or virtual camera."""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from contextlib import ExitStack
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from app.braille import BrailleTranslator
from app.errors import BadInput, ExitCode, UsageError
from app.output import emit_json, say
from drivers.cells import dots_of
from drivers.ptz.base import PtzCamera
from vision.ocr import best_engine
from vision.ocr.select import ENGINE_CHOICES
from vision.ptz.annotate import demo_view
from vision.ptz.calibrate import LAYOUTS, Calibration, calibrate, calibrate_frames
from vision.ptz.frames import capture_views, load_frames, save_frames
from vision.ptz.homography import CalibrationError
from vision.ptz.pictures import view_px_per_mm
from vision.ptz.pipeline import PtzReading, read_ptz
from vision.ptz.scene import LIGHTINGS, Scene


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("ptz", help="read a page on the table with a pan-tilt-zoom camera")
    inner: argparse._SubParsersAction[argparse.ArgumentParser] = p.add_subparsers(
        dest="ptz_command", metavar="ACTION", parser_class=type(p)
    )

    c = inner.add_parser("calibrate", help="calibrate on the symbol chessboard (done once)")
    src = c.add_mutually_exclusive_group(required=True)
    src.add_argument("--simulate", action="store_true", help="use the virtual PTZ camera")
    src.add_argument("--camera", metavar="PORT", help="Sony VISCA camera on serial PORT")
    src.add_argument("--images", metavar="DIR", help="frames taken before (zoom0.png, ...)")
    c.add_argument("--out", required=True, metavar="FILE", help="write the calibration here")
    c.add_argument(
        "--no-refine",
        action="store_true",
        help="keep the paper's H1 (SIFT) and H2 (four vertices) without refitting on the grid",
    )
    c.add_argument(
        "--layout",
        choices=LAYOUTS,
        default="fitted",
        help="views fitted to the frame and the perspective (default), or the first 3 x 6 grid",
    )
    _camera_options(c)
    c.add_argument("--json", action="store_true", help="print one JSON document")
    c.set_defaults(handler=run_calibrate)

    r = inner.add_parser("read", help="read the page: word boxes, zoomed cuts, one OCR call")
    src = r.add_mutually_exclusive_group(required=True)
    src.add_argument("--simulate", metavar="PAGE", help="virtual camera looking at page image")
    src.add_argument("--camera", metavar="PORT", help="Sony VISCA camera on serial PORT")
    src.add_argument("--images", metavar="DIR", help="frames taken before (zoom0.png, ...)")
    r.add_argument("--calib", required=True, metavar="FILE", help="the calibration file")
    r.add_argument("--lighting", choices=LIGHTINGS, default="even", help="virtual lighting")
    r.add_argument("--annotate", metavar="DIR", help="write the demo view of each word here")
    r.add_argument("--engine", choices=ENGINE_CHOICES, help="OCR engine (default auto)")
    r.add_argument("--grade", type=int, choices=[1, 2], default=2, help="braille grade")
    r.add_argument("--code", choices=["ueb", "ebae"], default="ueb", help="braille code")
    _camera_options(r)
    r.add_argument("--json", action="store_true", help="print one JSON document")
    r.set_defaults(handler=run_read)

    def no_action(_args: argparse.Namespace) -> int:
        p.print_help()
        return int(ExitCode.USAGE)

    p.set_defaults(handler=no_action)


def _camera_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--video", default="0", metavar="DEVICE", help="video device of --camera")
    p.add_argument("--address", type=int, default=1, help="VISCA camera address (1-7)")
    p.add_argument(
        "--home-pose", metavar="PAN,TILT", help="--camera: pose that sees the whole board"
    )
    p.add_argument("--save-frames", metavar="DIR", help="also write the frames taken to DIR")


def _open_camera(args: argparse.Namespace, stack: ExitStack) -> PtzCamera:
    from drivers.ptz.video import opencv_frames
    from drivers.ptz.visca import ViscaCamera

    # The serial port first: a missing camera is the likelier fault and the clearer message.
    cam = ViscaCamera(args.camera, address=args.address)
    stack.callback(cam.close)
    frames, release = opencv_frames(args.video)
    stack.callback(release)
    cam.set_frames(frames)
    return cam


def _home_pose(args: argparse.Namespace) -> tuple[float, float]:
    if not args.home_pose:
        return (0.0, 0.0)
    try:
        pan, tilt = (float(x) for x in args.home_pose.split(","))
    except ValueError as exc:
        raise UsageError(f"--home-pose wants PAN,TILT in degrees, not {args.home_pose!r}") from exc
    return pan, tilt


def _load_calibration(path: str) -> Calibration:
    try:
        return Calibration.load(path)
    except CalibrationError as exc:
        raise BadInput(str(exc)) from exc


def run_calibrate(args: argparse.Namespace) -> ExitCode:
    with ExitStack() as stack:
        if args.images:
            zoom0, views, home, poses = load_frames(args.images)
            if not poses:
                raise BadInput(f"{args.images} has no poses.json: the views' poses are needed")
            calib = calibrate_frames(
                zoom0,
                list(zip(poses, views, strict=True)),
                home,
                refine=not args.no_refine,
                layout=args.layout,
            )
            frames = [zoom0, *views]
        else:
            if args.simulate:
                from drivers.ptz.virtual import VirtualPtzCamera

                scene = Scene()
                cam: PtzCamera = VirtualPtzCamera(scene)
                home = scene.home_pose()
            else:
                cam = _open_camera(args, stack)
                home = _home_pose(args)
            calib, frames = calibrate(cam, home, refine=not args.no_refine, layout=args.layout)
    try:
        calib.save(args.out)
    except OSError as exc:
        raise BadInput(f"cannot write {args.out}: {exc.strerror or exc}") from exc
    if args.save_frames:
        poses = [(v.pan_deg, v.tilt_deg, v.zoom) for v in calib.views]
        save_frames(args.save_frames, frames[0], frames[1:], calib.home, poses)
    doc = calibration_report(calib, args.out)
    if args.json:
        emit_json(doc)
    else:
        say(
            f"Calibration written to {args.out} "
            f"({len(calib.views)} views, {calib.layout} layout, {calib.duration_s:.1f} s)."
        )
        say(
            f"Board at {calib.board_distance_mm:.0f} mm, tilted {calib.board_tilt_deg:.1f} deg; "
            f"H0 error {calib.h0_error_px:.2f} px."
        )
        rows: list[dict[str, Any]] = doc["views"]  # type: ignore[assignment]
        for i, v in enumerate(rows):
            say(
                f"view {i + 1:2d}: pan {v['pan_deg']:7.2f} tilt {v['tilt_deg']:6.2f} "
                f"zoom {v['zoom']:5.2f} ({v['px_per_mm']:.1f} px/mm)  H1 {v['h1_error_px']:.2f} px "
                f"(SIFT {v['sift_error_px']:.2f} px, {v['h1_inliers']} inliers)  "
                f"H2 {v['h2_error_px']:.2f} px"
            )
    return ExitCode.OK


def calibration_report(calib: Calibration, out: str) -> dict[str, object]:
    return {
        "out": out,
        "duration_s": round(calib.duration_s, 2),
        "home": [round(x, 3) for x in calib.home],
        "board": {
            "distance_mm": round(calib.board_distance_mm, 1),
            "tilt_deg": round(calib.board_tilt_deg, 2),
            "h0_error_px": round(calib.h0_error_px, 3),
        },
        "frame_px_per_mm": calib.frame_px_per_mm,
        "layout": calib.layout,
        "views": [
            {
                "pan_deg": round(v.pan_deg, 3),
                "tilt_deg": round(v.tilt_deg, 3),
                "zoom": round(v.zoom, 3),
                # What the view resolves on the table at its centre, from H2.
                "px_per_mm": round(view_px_per_mm(v.h2, calib.frame_px_per_mm), 2),
                "h1_error_px": round(v.h1_error_px, 3),
                "sift_error_px": round(v.sift_error_px, 3),
                "h1_inliers": v.h1_inliers,
                "h2_error_px": round(v.h2_error_px, 3),
                "grid_corners": v.grid_corners,
                "square": list(v.square),
            }
            for v in calib.views
        ],
    }


def run_read(args: argparse.Namespace) -> ExitCode:
    calib = _load_calibration(args.calib)
    t_capture = time.perf_counter()
    with ExitStack() as stack:
        if args.images:
            zoom0, views, _home, _poses = load_frames(args.images)
        else:
            if args.simulate:
                from drivers.ptz.virtual import VirtualPtzCamera

                if not Path(args.simulate).exists():
                    raise BadInput(f"no such page image: {args.simulate}")
                cam: PtzCamera = VirtualPtzCamera(Scene.for_page(args.simulate, args.lighting))
            else:
                cam = _open_camera(args, stack)
            zoom0, views = capture_views(cam, calib)
    capture_ms = (time.perf_counter() - t_capture) * 1000
    if args.save_frames:
        poses = [(v.pan_deg, v.tilt_deg, v.zoom) for v in calib.views]
        save_frames(args.save_frames, zoom0, views, calib.home, poses)
    engine = best_engine(args.engine)
    try:
        try:
            reading = read_ptz(zoom0, views, calib, engine)
        except ValueError as exc:
            raise BadInput(str(exc)) from exc
    finally:
        engine.close()
    translator = BrailleTranslator(args.grade, args.code)
    text = reading.text
    braille = "\n".join(translator.translate(line).unicode for line in text.splitlines())
    annotated = 0
    if args.annotate:
        annotated = write_annotations(Path(args.annotate), zoom0, reading, translator.translate)
    if args.json:
        emit_json(
            {
                "text": text,
                "words": [w.as_json() for w in reading.words],
                "braille": braille,
                "grade": args.grade,
                "code": args.code,
                "engine": engine.name,
                "timings_ms": {k: round(v, 1) for k, v in reading.timings_ms.items()},
                "total_ms": round(sum(reading.timings_ms.values()), 1),
                "capture_ms": round(capture_ms, 1),
                "word_boxes": reading.boxes_found,
                "cuts": len(reading.cuts),
                "boxes_unplaced": reading.boxes_unplaced,
                "mean_enlargement": round(reading.mean_enlargement, 2),
                "layout_px": [int(reading.layout.shape[1]), int(reading.layout.shape[0])],
                "annotated": annotated,
            }
        )
    else:
        if not text:
            say("No text found on the page.")
        for line in text.splitlines():
            say(line)
        say("Stages (ms): " + ", ".join(f"{k} {v:.0f}" for k, v in reading.timings_ms.items()))
    return ExitCode.OK


def write_annotations(
    folder: Path,
    zoom0: np.ndarray,
    reading: PtzReading,
    translate: Callable[[str], object],
) -> int:
    """One demo picture per recognised word (word_0001.png, ...)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BadInput(f"cannot write to {folder}: {exc.strerror or exc}") from exc
    for i, (word, lbox) in enumerate(zip(reading.words, reading.layout_boxes, strict=True)):
        crop = reading.layout[lbox.y : lbox.y2, lbox.x : lbox.x2]
        cells = getattr(translate(word.text), "cells", ())
        picture = demo_view(zoom0, word.box, crop, [dots_of(c) for c in cells], word.text)
        if not cv2.imwrite(str(folder / f"word_{i + 1:04d}.png"), picture):
            raise BadInput(f"cannot write pictures to {folder}")
    return len(reading.words)
