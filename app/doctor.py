"""`fingereye doctor`: is everything Finger-Eye needs installed and reachable?"""

from __future__ import annotations

import ctypes.util
import glob
import importlib.util
import shutil
import subprocess
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from app.i18n import _

OK, MISSING, OPTIONAL = "ok", "missing", "optional"


@dataclass(frozen=True)
class Check:
    name: str
    status: str  # ok | missing | optional (absent, but nothing the simulated demo needs)
    detail: str
    fix: str = ""
    required: bool = True  # needed by the demo on the simulators

    def as_json(self) -> dict[str, object]:
        return {
            "name": self.name,
            "status": self.status,
            "detail": self.detail,
            "fix": self.fix,
            "required": self.required,
        }


def _run(cmd: list[str], timeout: float = 10) -> str | None:
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return (out.stdout + out.stderr).strip()


def check_tesseract() -> Check:
    exe = shutil.which("tesseract")
    if not exe:
        return Check("tesseract", MISSING, "tesseract not on PATH", "apt install tesseract-ocr")
    out = _run([exe, "--version"]) or ""
    return Check("tesseract", OK, out.splitlines()[0] if out else exe)


def check_tesseract_eng() -> Check:
    from vision.errors import MissingOcrEngine
    from vision.ocr.base import find_tessdata

    try:
        path = find_tessdata()
    except MissingOcrEngine as exc:
        return Check("tesseract eng data", MISSING, str(exc), "apt install tesseract-ocr-eng")
    return Check("tesseract eng data", OK, str(path / "eng.traineddata"))


def check_tesserocr() -> Check:
    if importlib.util.find_spec("tesserocr") is None:
        return Check(
            "tesserocr",
            OPTIONAL,
            "not installed; pytesseract's subprocess is used (slower)",
            "pip install tesserocr",
            required=False,
        )
    import tesserocr

    return Check("tesserocr", OK, tesserocr.tesseract_version().splitlines()[0], required=False)


def check_liblouis() -> Check:
    try:
        import louis
    except ImportError:
        return Check(
            "liblouis", MISSING, "python3-louis not importable", "apt install python3-louis"
        )
    if not hasattr(louis, "translate"):
        return Check(
            "liblouis", MISSING, "PyPI's unrelated 'louis' shadows liblouis", "pip uninstall louis"
        )
    return Check("liblouis", OK, f"liblouis {louis.version()} ({louis.__file__})")


def check_braille_tables() -> Check:
    from app.braille import TABLES

    try:
        import louis
    except ImportError:
        return Check("braille tables", MISSING, "liblouis missing", "apt install liblouis-data")
    bad = []
    for table in TABLES.values():
        try:
            louis.checkTable([table])
        except RuntimeError:
            bad.append(table)
    if bad:
        return Check(
            "braille tables", MISSING, "missing: " + ", ".join(bad), "apt install liblouis-data"
        )
    return Check("braille tables", OK, "UEB and EBAE grade 1 and 2: " + ", ".join(TABLES.values()))


def check_espeak() -> Check:
    lib = ctypes.util.find_library("espeak-ng")
    exe = shutil.which("espeak-ng")
    if not lib:
        return Check("espeak-ng", MISSING, "libespeak-ng not found", "apt install espeak-ng")
    version = (_run([exe, "--version"]) or "").splitlines()[0] if exe else lib
    return Check("espeak-ng", OK, version)


def check_pyttsx3_voices() -> Check:
    if importlib.util.find_spec("pyttsx3") is None:
        return Check("pyttsx3 voices", MISSING, "pyttsx3 not installed", "make setup")
    exe = shutil.which("espeak-ng")
    out = _run([exe, "--voices=en"]) if exe else None
    count = max(0, len(out.splitlines()) - 1) if out else 0
    if not count:
        return Check(
            "pyttsx3 voices", MISSING, "no English espeak-ng voices", "apt install espeak-ng-data"
        )
    return Check("pyttsx3 voices", OK, f"{count} English espeak-ng voices")


def check_portaudio() -> Check:
    lib = ctypes.util.find_library("portaudio")
    if not lib:
        return Check("PortAudio", MISSING, "libportaudio2 not found", "apt install libportaudio2")
    return Check("PortAudio", OK, lib)


def _audio_device(kind: str) -> Check:
    name = f"audio {kind}"
    try:
        import sounddevice as sd

        dev = sd.query_devices(kind=kind)
    except Exception as exc:  # PortAudio's errors when nothing is there
        use = "speech goes to a silent sink" if kind == "output" else "voice control is off"
        return Check(
            name, OPTIONAL, f"no {kind} device ({exc}); {use}", "connect a sound device", False
        )
    return Check(name, OK, str(dev.get("name", "default")), required=False)


def check_audio_output() -> Check:
    return _audio_device("output")


def check_audio_input() -> Check:
    return _audio_device("input")


def check_pocketsphinx() -> Check:
    if importlib.util.find_spec("pocketsphinx") is None:
        return Check("pocketsphinx", MISSING, "not installed", "make setup")
    import pocketsphinx

    model = Path(pocketsphinx.get_model_path()) / "en-us"
    if not (model / "en-us").exists() and not model.exists():
        return Check(
            "pocketsphinx",
            MISSING,
            f"en-us model missing under {model}",
            "pip install pocketsphinx",
        )
    return Check("pocketsphinx", OK, f"en-us model at {model}")


def check_i2c() -> Check:
    buses = sorted(glob.glob("/dev/i2c-*"))
    if not buses:
        return Check(
            "I2C buses",
            OPTIONAL,
            "none: the glove simulator is used",
            "enable I2C (raspi-config)",
            False,
        )
    return Check("I2C buses", OK, ", ".join(buses), required=False)


def check_cameras() -> Check:
    cams = sorted(glob.glob("/dev/video*"))
    if not cams:
        return Check(
            "cameras",
            OPTIONAL,
            "none: the simulated fingertip camera is used",
            "connect a camera",
            False,
        )
    return Check("cameras", OK, ", ".join(cams), required=False)


def language_status() -> dict[str, dict[str, bool]]:
    """For each reading language: is its OCR data, braille table and espeak-ng voice here?"""
    from profiles.languages import LANGUAGES
    from vision.ocr import installed_languages

    ocr = installed_languages()
    exe = shutil.which("espeak-ng")
    listing = _run([exe, "--voices"]) if exe else None
    voices: set[str] = set()
    for line in (listing or "").splitlines()[1:]:  # Pty Language Age/Gender VoiceName File
        cols = line.split()
        if len(cols) > 4:
            voices.update((cols[1], cols[4].rsplit("/", 1)[-1]))
    try:
        import louis
    except ImportError:
        louis = None

    def table_ok(table: str) -> bool:
        if louis is None:
            return False
        try:
            louis.checkTable([table])
        except RuntimeError:
            return False
        return True

    return {
        code: {
            "ocr": row.tesseract in ocr,
            "braille": all(table_ok(t) for t in row.braille.values()),
            "speech": row.voice in voices,
        }
        for code, row in LANGUAGES.items()
    }


def check_languages() -> Check:
    status = language_status()
    complete = [code for code, parts in status.items() if all(parts.values())]
    lacking = {code: [k for k, ok in parts.items() if not ok] for code, parts in status.items()}
    lacking = {code: parts for code, parts in lacking.items() if parts}
    detail = _("complete: {codes}").format(codes=" ".join(complete) or _("none"))
    if lacking:
        detail += _("; missing: {what}").format(
            what=", ".join(f"{c} ({'/'.join(p)})" for c, p in lacking.items())
        )
    detail += _("; voice commands stay English")
    if not lacking:
        return Check("reading languages", OK, detail, required=False)
    fix = "bash packaging/install-deps.sh --languages " + ",".join(lacking)
    return Check("reading languages", OPTIONAL, detail, fix, False)


def check_brltty() -> Check:
    exe = shutil.which("brltty")
    has_api = importlib.util.find_spec("brlapi") is not None
    if not exe or not has_api:
        what = "brltty" if not exe else "python3-brlapi"
        return Check(
            "BRLTTY",
            OPTIONAL,
            f"{what} not installed; braille displays unavailable",
            "apt install brltty python3-brlapi",
            False,
        )
    version = (_run([exe, "--version"]) or "").splitlines()
    return Check("BRLTTY", OK, version[0] if version else exe, required=False)


def check_rapidocr() -> Check:
    """RapidOCR and its bundled models, found without loading them (no side effects)."""
    from importlib import metadata

    from vision.ocr.rapidocr_engine import models_present

    fix = "pip install rapidocr onnxruntime (make setup)"
    missing = [m for m in ("rapidocr", "onnxruntime") if importlib.util.find_spec(m) is None]
    if missing:
        return Check(
            "rapidocr",
            OPTIONAL,
            f"{' and '.join(missing)} not installed; auto reads with Tesseract alone "
            "(weaker on small and photographed print)",
            fix,
            required=False,
        )
    absent = models_present()
    if absent:
        return Check(
            "rapidocr",
            OPTIONAL,
            f"model {absent[0].name} missing from the rapidocr wheel; Tesseract alone is used",
            "pip install --force-reinstall rapidocr",
            required=False,
        )
    versions = (
        f"rapidocr {metadata.version('rapidocr')}, onnxruntime {metadata.version('onnxruntime')}"
    )
    return Check("rapidocr", OK, f"{versions}, bundled PP-OCR models present", required=False)


def check_ocr_engines() -> Check:
    """Which engines `auto` will read with here."""
    from vision.ocr.select import available_engines

    names = [cls.name for cls in available_engines()]
    tess = [n for n in names if n in ("tesserocr", "pytesseract")]
    if not names:
        return Check("ocr engines", MISSING, "none usable", "apt install tesseract-ocr-eng")
    if not tess:
        detail = "rapidocr only: no Tesseract (reading order of columns is weaker)"
    elif "rapidocr" not in names:
        detail = f"{tess[0]} only: auto reads with Tesseract alone"
    else:
        detail = f"auto = {tess[0]} + rapidocr"
    return Check("ocr engines", OK, detail)


CHECKS: tuple[Callable[[], Check], ...] = (
    check_tesseract,
    check_tesseract_eng,
    check_tesserocr,
    check_rapidocr,
    check_ocr_engines,
    check_liblouis,
    check_braille_tables,
    check_espeak,
    check_pyttsx3_voices,
    check_languages,
    check_portaudio,
    check_audio_output,
    check_audio_input,
    check_pocketsphinx,
    check_i2c,
    check_cameras,
    check_brltty,
)


def run_checks() -> list[Check]:
    results = []
    for check in CHECKS:
        try:
            results.append(check())
        except Exception as exc:  # a broken probe is reported, never a crash of doctor itself
            results.append(
                Check(check.__name__.removeprefix("check_"), MISSING, f"check failed: {exc}")
            )
    return results


def demo_ready(results: list[Check]) -> bool:
    return all(c.status == OK for c in results if c.required)
