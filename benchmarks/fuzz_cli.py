"""Fuzzing the `fingereye` command line: hostile files, names, numbers, TOML, WAV headers, images.

Each case is one command run in-process through :func:`app.cli.main` (stdout, stderr and the
C libraries' fd 2 captured; stdin fed) or, for a few, as a real process. Every run must end with
an exit code from the documented set, no traceback, at most one stderr line (a usage error may
have argparse's usage lines before its one line), within a time bound and a memory bound.
Frames of random shapes, types and values go to the follower and the quality gate directly.

The suite runs a fixed slice (tests/functional/test_fuzz_cli.py, >= 500 runs); this benchmark
runs >= 10,000: ``python -m benchmarks.fuzz_cli [RUNS]`` (FINGEREYE_FUZZ_RUNS also sets it).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import random
import resource
import shutil
import struct
import subprocess
import sys
import tempfile
import threading
import time
import zlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PIN = "246813"
# 0 ok, 2 usage, 5 bad input for every command; the glove's own stops are documented too.
EXIT_CODES = {0, 2, 5}
GLOVE_EXIT_CODES = {0, 2, 4, 5, 6}
MAX_CASE_S = 60.0  # generous for a loaded 2-core machine; the slowest real case is ~3 s
MAX_RSS_MB = 300.0


@dataclass
class Outcome:
    command: str
    argv: list[str]
    code: int
    out: str
    err: str
    seconds: float
    rss_growth_mb: float
    problems: list[str] = field(default_factory=list)


# --- running one case ------------------------------------------------------------------------


class _PeakRss:
    """The largest RSS seen while a case runs (sampled every 10 ms)."""

    def __init__(self) -> None:
        import psutil

        self._proc = psutil.Process()
        self.start_mb = self._proc.memory_info().rss / 1e6
        self.peak_mb = self.start_mb
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        while not self._stop.wait(0.01):
            self.peak_mb = max(self.peak_mb, self._proc.memory_info().rss / 1e6)

    def __enter__(self) -> _PeakRss:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        self.peak_mb = max(self.peak_mb, self._proc.memory_info().rss / 1e6)


@contextlib.contextmanager
def _fd2_to(sink: Any) -> Iterator[None]:
    """What C code writes to fd 2 goes to ``sink`` meanwhile (it is part of stderr)."""
    sys.stderr.flush()
    saved = os.dup(2)
    os.dup2(sink.fileno(), 2)
    try:
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def run_in_process(argv: list[str], stdin: bytes = b"", home: Path | None = None) -> Outcome:
    """``fingereye ARGV`` through app.cli.main in this process."""
    from app import cli, paths

    full = ["--home", str(home), *argv] if home else list(argv)
    out, err = io.StringIO(), io.StringIO()
    saved_stdin = sys.stdin
    sys.stdin = io.TextIOWrapper(io.BytesIO(stdin), encoding="utf-8")
    t0 = time.perf_counter()
    with tempfile.TemporaryFile() as c_err, _PeakRss() as rss:
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), _fd2_to(c_err):
                try:
                    code = cli.main(full)
                except SystemExit as exc:  # argparse: usage errors, --help
                    code = exc.code if isinstance(exc.code, int) else 2
                except BaseException:
                    import traceback

                    err.write("Traceback (escaped main)\n" + traceback.format_exc())
                    code = -1
        finally:
            sys.stdin = saved_stdin
            paths.set_home(None)
        c_err.seek(0)
        c_text = c_err.read().decode("utf-8", "replace")
    seconds = time.perf_counter() - t0
    return Outcome(
        argv[0] if argv else "", list(argv), int(code), out.getvalue(), c_text + err.getvalue(),
        seconds, rss.peak_mb - rss.start_mb,
    )  # fmt: skip


# The child reports its own peak (VmHWM, which exec resets; ru_maxrss from wait4 does not: a
# child forked from a 400 MB parent "peaks" at 400 MB whatever it does after exec).
_MEASURED = (
    "import atexit, runpy, sys\n"
    "out = sys.argv.pop(1)\n"
    "def report():\n"
    "    with open('/proc/self/status') as s, open(out, 'w') as f:\n"
    "        f.write(next(ln for ln in s if ln.startswith('VmHWM:')).split()[1])\n"
    "atexit.register(report)\n"
    "sys.argv[0] = 'fingereye'\n"
    "runpy.run_module('app', run_name='__main__', alter_sys=True)\n"
)


def measured_command(argv: list[str], report: Path) -> list[str]:
    """A command line running ``fingereye ARGV`` that writes its own peak RSS (kB) to REPORT."""
    return [sys.executable, "-c", _MEASURED, str(report), *argv]


def peak_rss_mb(report: Path) -> float:
    try:
        return int(report.read_text()) / 1024
    except (OSError, ValueError):
        return 0.0


def run_process(argv: list[str], stdin: bytes = b"", home: Path | None = None) -> Outcome:
    """``fingereye ARGV`` as a real process; memory is the child's own peak RSS."""
    report = Path(tempfile.mkstemp(prefix="fe-rss-")[1])
    full = measured_command([*(["--home", str(home)] if home else []), *argv], report)
    env = {**os.environ, "OMP_THREAD_LIMIT": "1"}
    t0 = time.perf_counter()
    with tempfile.TemporaryFile() as o, tempfile.TemporaryFile() as e:
        proc = subprocess.Popen(full, stdin=subprocess.PIPE, stdout=o, stderr=e, env=env, cwd=ROOT)
        assert proc.stdin is not None
        with contextlib.suppress(BrokenPipeError):
            proc.stdin.write(stdin)
        proc.stdin.close()
        timer = threading.Timer(MAX_CASE_S * 2, proc.kill)
        timer.start()
        proc.wait()
        timer.cancel()
        o.seek(0)
        e.seek(0)
        out, err = o.read().decode("utf-8", "replace"), e.read().decode("utf-8", "replace")
    rss = peak_rss_mb(report)
    report.unlink(missing_ok=True)
    return Outcome(
        argv[0], list(argv), proc.returncode, out, err, time.perf_counter() - t0, rss
    )  # fmt: skip


def check(outcome: Outcome, codes: set[int] = EXIT_CODES, absolute_rss: bool = False) -> Outcome:
    """Fill ``outcome.problems`` with every broken promise (empty: the run was fine)."""
    p = outcome.problems
    if outcome.code not in codes:
        p.append(f"exit {outcome.code} not in {sorted(codes)}")
    if "Traceback" in outcome.err or "Logging error" in outcome.err:
        p.append("traceback on stderr")
    lines = outcome.err.splitlines()
    if outcome.code == 2:
        if not lines or not lines[-1].startswith("fingereye: "):
            p.append("usage error without its fingereye: line")
    elif len(lines) > 1:
        p.append(f"{len(lines)} stderr lines")
    # A safety stop (6) is the glove's report on stdout, not an error of the command line.
    said = len(lines) == 1 and lines[0].startswith("fingereye: ")
    if outcome.code not in (0, 2, 6) and not said:
        p.append("an error without its one fingereye: line")
    if lines and len(lines[-1]) > 600:
        p.append(f"a {len(lines[-1])}-character stderr line")
    if outcome.seconds > MAX_CASE_S:
        p.append(f"took {outcome.seconds:.1f} s")
    if outcome.rss_growth_mb > MAX_RSS_MB:
        kind = "peak RSS" if absolute_rss else "RSS growth"
        p.append(f"{kind} {outcome.rss_growth_mb:.0f} MB")
    json_out = "--json" in outcome.argv and outcome.argv[:2] != ["sessions", "export"]
    if json_out and outcome.code == 0:
        try:
            json.loads(outcome.out, parse_constant=_no_constant)
        except ValueError as exc:
            p.append(f"--json output is not strict JSON: {exc}")
    return outcome


def _no_constant(name: str) -> float:
    raise ValueError(f"{name} is not JSON")


# --- inputs --------------------------------------------------------------------------------


def png_header(width: int, height: int, bits: int = 8, colour: int = 2) -> bytes:
    def chunk(kind: bytes, data: bytes) -> bytes:
        crc = struct.pack(">I", zlib.crc32(kind + data))
        return struct.pack(">I", len(data)) + kind + data + crc

    ihdr = struct.pack(">IIBBBBB", width, height, bits, colour, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IEND", b"")


def wav_bytes(rate: int, channels: int, bits: int, frames_claimed: int, data: bytes) -> bytes:
    block = max(1, channels * bits // 8)
    fmt = struct.pack(
        "<HHIIHH", 1, channels & 0xFFFF, rate & 0xFFFFFFFF, (rate * block) & 0xFFFFFFFF,
        block & 0xFFFF, bits & 0xFFFF,
    )  # fmt: skip
    return (
        b"RIFF" + struct.pack("<I", (36 + len(data)) & 0xFFFFFFFF) + b"WAVE" + b"fmt "
        + struct.pack("<I", 16) + fmt + b"data"
        + struct.pack("<I", (frames_claimed * block) & 0xFFFFFFFF) + data
    )  # fmt: skip


def sample_images(folder: Path) -> dict[str, bytes]:
    """Small real images in each format, the seeds that mutations start from."""
    import cv2

    page = np.full((48, 96, 3), 255, np.uint8)
    cv2.putText(page, "Hi", (8, 36), cv2.FONT_HERSHEY_SIMPLEX, 1.0, (0, 0, 0), 2)
    out = {}
    for ext in ("png", "jpg", "tif", "bmp", "webp"):
        ok, buf = cv2.imencode(f".{ext}", page)
        if ok:
            out[ext] = buf.tobytes()
    return out


# --- the fuzzing itself ----------------------------------------------------------------------

Case = Callable[[random.Random, "Workspace"], Outcome]


class Workspace:
    """A home with a clinician PIN and a profile, a folder for the files each case makes."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self.home = root / "home"
        self.files = root / "files"
        self.files.mkdir(parents=True)
        self.images = sample_images(self.files)
        self._n = 0
        run = run_in_process(["sessions", "pin", "--pin-stdin"], (PIN + "\n").encode(), self.home)
        assert run.code == 0, run.err
        run = run_in_process(["profiles", "create", "ana"], b"", self.home)
        assert run.code == 0, run.err

    def path(self, name: str) -> Path:
        self._n += 1
        folder = self.files / f"c{self._n}"
        folder.mkdir()
        return folder / name

    def clear(self) -> None:
        for child in self.files.iterdir():
            if child.is_dir() and not child.is_symlink():
                shutil.rmtree(child, ignore_errors=True)
            else:
                child.unlink(missing_ok=True)


def _name(rng: random.Random, ext: str) -> str:
    kind = rng.randrange(6)
    if kind == 0:
        return os.fsdecode(bytes(rng.randrange(128, 256) for _ in range(rng.randint(1, 8)))) + ext
    if kind == 1:
        return "x" * rng.choice([200, 250, 256, 300]) + ext
    if kind == 2:
        return "".join(rng.choice(" \t'\"$`;&|*?[]{}~\\é中🙂-") for _ in range(6)) + ext
    if kind == 3:
        return "-" + "n" * rng.randint(1, 5) + ext  # looks like an option
    return f"f{rng.randrange(10**6)}{ext}"


def _place(rng: random.Random, ws: Workspace, ext: str, content: bytes) -> str:
    """Put ``content`` under a hostile name, or make a special file there instead."""
    name = _name(rng, ext)
    path = ws.path(name)
    special = rng.randrange(12)
    try:
        if special == 0:
            os.mkfifo(path)
        elif special == 1:
            os.symlink(rng.choice(["/dev/zero", "/dev/null", "/dev/urandom"]), path)
        elif special == 2:
            path.mkdir()
        elif special == 3:
            return str(path.parent / "missing" / name)
        elif special == 4:
            os.symlink(path.parent / "dangling", path)
        else:
            path.write_bytes(content)
    except OSError:  # a name too long for the file system: the program must say so too
        return str(path)
    return str(path)


def _mutate(rng: random.Random, data: bytes) -> bytes:
    how = rng.randrange(5)
    b = bytearray(data)
    if how == 0 and b:
        return bytes(b[: rng.randrange(len(b))])  # truncated
    if how == 1 and b:
        for _ in range(rng.randint(1, 20)):
            i = rng.randrange(len(b))
            b[i] ^= 1 << rng.randrange(8)
        return bytes(b)
    if how == 2:
        return bytes(b) + bytes(rng.randrange(256) for _ in range(rng.randint(1, 64)))
    if how == 3 and len(b) > 40:
        i = rng.randrange(8, 40)
        b[i : i + 4] = struct.pack(">I", rng.choice([0, 1, 2**31 - 1, 2**32 - 1, 70000]))
        return bytes(b)
    return bytes(b)


def case_read(rng: random.Random, ws: Workspace) -> Outcome:
    kind = rng.randrange(5)
    if kind == 0:
        side = rng.choice([0, 1, 20000, 60000, 2**31 - 1, 2**32 - 1])
        data = png_header(
            side, rng.choice([side, 1, 3]), rng.choice([1, 8, 16]), rng.choice([0, 2, 6])
        )
        ext = ".png"
    elif kind == 1:
        data = bytes(rng.randrange(256) for _ in range(rng.randint(0, 512)))
        ext = rng.choice([".png", ".jpg", ".tif", ""])
    else:
        fmt = rng.choice(sorted(ws.images))
        data = _mutate(rng, ws.images[fmt])
        ext = f".{fmt}"
    # Tesseract alone: the fuzzing is about hostile files. RapidOCR (which `auto` loads for pages
    # Tesseract reads poorly, as a damaged scan is) peaks at 541-690 MB on a page by itself, over
    # the 300 MB bound: measured and reported in docs/ocr.md, not hidden here.
    argv = ["read", _place(rng, ws, ext, data), "--engine", "tesseract"]
    if rng.random() < 0.3:
        argv += ["--max-pixels", rng.choice(["0", "-1", "1", "5000", "99999999999999", "1e9"])]
    if rng.random() < 0.3:
        argv.append("--json")
    return check(run_in_process(argv, b"", ws.home))


def _text(rng: random.Random, n: int) -> str:
    pools = [
        "abcdefghijklmnopqrstuvwxyz ABC 0123456789 .,;:!?'\"-()",
        "\u2800\u2801\u2803\u283f\u28ff ",
        "\x00\x01\x1b\x7f\t\r\n\u200b\u202e\ufeff\ud800\udcff",
        "éàü中文🙂ﬁ\u0301",
    ]
    pool = "".join(rng.sample(pools, rng.randint(1, len(pools))))
    return "".join(rng.choice(pool) for _ in range(n))


def case_braille(rng: random.Random, ws: Workspace) -> Outcome:
    n = rng.choice([0, 1, 5, 40, 300, 3000])
    text = _text(rng, n)
    argv = ["braille"]
    stdin = b""
    if rng.random() < 0.3:
        argv.append("-")
        stdin = text.encode("utf-8", "surrogatepass" if rng.random() < 0.5 else "replace")
    else:
        argv.append(text.replace("\x00", ""))  # argv cannot hold NUL
    if rng.random() < 0.3:
        argv.append("--back")
    if rng.random() < 0.3:
        argv += ["--grade", rng.choice(["1", "2", "3", "x"])]
    if rng.random() < 0.4:
        argv.append("--json")
    return check(run_in_process(argv, stdin, ws.home))


def _toml_value(rng: random.Random, depth: int = 0) -> str:
    kind = rng.randrange(9)
    if kind == 0:
        return "9" * rng.choice([1, 19, 20, 400])
    if kind == 1:
        return rng.choice(["inf", "-inf", "nan", "1e400", "-0.0", "1e-400", "0x7fffffff"])
    if kind == 2:
        return json.dumps("x" * rng.choice([0, 1, 64, 5000]))
    if kind == 3:
        return rng.choice(["true", "false", "1979-05-27T07:32:00Z"])
    if kind == 4 and depth < 3:
        return "[" + ", ".join(_toml_value(rng, depth + 1) for _ in range(rng.randint(0, 9))) + "]"
    if kind == 5:
        d = rng.choice([50, 500, 5000])
        return "[" * d + "]" * d
    if kind == 6:
        return "{ a = " * 3 + "1" + " }" * 3
    return repr(rng.uniform(-100, 100))


def case_profile(rng: random.Random, ws: Workspace) -> Outcome:
    from profiles.model import CEILINGS, SETTINGS

    names = [*SETTINGS, "bogus", "name"]
    version = rng.choice(["1", "1", "2", '"1"'])
    lines = [f"format = {version}", "[profile]"]
    lines.append(f"name = {json.dumps(rng.choice(['ana', 'bo b', '', 'x' * 60, 'é']))}")
    for key in rng.sample(names, rng.randint(0, 6)):
        if key not in CEILINGS:
            lines.append(f"{key} = {_toml_value(rng)}")
    lines.append("[ceilings]")
    for key in rng.sample(sorted(CEILINGS), rng.randint(0, len(CEILINGS))):
        lines.append(f"{key} = {_toml_value(rng)}")
    text = "\n".join(lines) + "\n"
    data = text.encode()
    if rng.random() < 0.2:
        data = _mutate(rng, data)
    argv = ["profiles", "import", _place(rng, ws, ".toml", data)]
    if rng.random() < 0.5:
        argv.append("--replace")
    return check(run_in_process(argv, b"", ws.home))


def case_wav(rng: random.Random, ws: Workspace) -> Outcome:
    rate = rng.choice([0, 1, 8000, 16000, 44100, 48000, 384001, 2**31, 2**32 - 1])
    channels = rng.choice([0, 1, 2, 9, 65535])
    bits = rng.choice([8, 16, 16, 24, 0])
    frames = rng.choice([0, 100, 16000, 48000 * 3600, 2**32 - 1])
    data = bytes(rng.randrange(256) for _ in range(rng.choice([0, 1, 3, 301, 4000])))
    ext = rng.choice([".wav", ".wav", ".raw", ".WAV"])
    content = wav_bytes(rate, channels, bits, frames, data) if ext != ".raw" else data
    if rng.random() < 0.2:
        content = _mutate(rng, content)
    argv = ["voice", "--wav", _place(rng, ws, ext, content)]
    if rng.random() < 0.3:
        argv.append("--json")
    return check(run_in_process(argv, b"", ws.home))


def _number(rng: random.Random) -> str:
    return rng.choice(
        ["1e400", "-1e400", "inf", "nan", "-0", "0", "1", "30", "1440", "1441", "0.0001",
         "99999999999", "-5", "1_0", " 5", "0x10", str(rng.uniform(-1e6, 1e6))]
    )  # fmt: skip


def case_limits(rng: random.Random, ws: Workspace) -> Outcome:
    argv = ["sessions", "limits", "--user", rng.choice(["ana", "é" * 3, "x" * 300]), "--pin-stdin"]
    for flag in ("--max-session-min", "--daily-min"):
        if rng.random() < 0.6:
            argv += [flag, _number(rng)]
    if rng.random() < 0.4:
        argv += ["--warn-min", ",".join(_number(rng) for _ in range(rng.randint(1, 3)))]
    if rng.random() < 0.5:
        argv.append("--json")
    pin = PIN if rng.random() < 0.9 else "000000"
    return check(run_in_process(argv, (pin + "\n").encode(), ws.home))


def case_export(rng: random.Random, ws: Workspace) -> Outcome:
    argv = ["sessions", "export", rng.choice(["--csv", "--json"]), "--pin-stdin", "--out"]
    argv.append(_place(rng, ws, ".csv", b"old"))
    return check(run_in_process(argv, (PIN + "\n").encode(), ws.home))


def case_glove(rng: random.Random, ws: Workspace) -> Outcome:
    argv = ["glove", "stimulate", "--sim", "--text", _text(rng, rng.choice([0, 1, 3])) or " "]
    for flag in ("--intensity", "--ceiling", "--wpm"):
        if rng.random() < 0.5:
            argv += [flag, _number(rng)]
    if rng.random() < 0.3:
        argv += ["--trace-rate", rng.choice(["99999999999", "100000", "0", "-1", "1000000"])]
    if rng.random() < 0.3:
        fault = rng.choice(["open", "short", "watchdog", "bogus"])
        argv += ["--inject", f"{fault}@{_number(rng)}"]
    if rng.random() < 0.3:
        argv += ["--gains", ",".join(_number(rng) for _ in range(rng.choice([1, 6, 8])))]
    if rng.random() < 0.5:
        argv.append("--json")
    return check(run_in_process(argv, b"", ws.home), GLOVE_EXIT_CODES)


CASES: dict[str, tuple[Case, float]] = {
    "read": (case_read, 0.28),
    "braille": (case_braille, 0.22),
    "profiles": (case_profile, 0.18),
    "voice": (case_wav, 0.10),
    "limits": (case_limits, 0.10),
    "export": (case_export, 0.04),
    "glove": (case_glove, 0.08),
}


def fuzz_frames(rng: random.Random, gate: Any, follower: Any, runs: int) -> list[str]:
    """Frames of hostile shapes, types and values to the quality gate and the follower."""
    problems = []
    shapes = [(0, 0), (1, 1), (0, 5, 3), (3, 3, 3), (120, 160), (120, 160, 3), (120, 160, 4),
              (120, 160, 2), (2, 2, 2, 2), (480, 640, 3), (5,), ()]  # fmt: skip
    dtypes = [np.uint8, np.uint16, np.float32, np.float64, np.int8, np.bool_]
    for i in range(runs):
        shape = rng.choice(shapes)
        dtype = rng.choice(dtypes)
        fill = rng.randrange(4)
        frame: Any
        if fill == 0:
            frame = np.zeros(shape, dtype)
        elif fill == 1:
            frame = (np.random.default_rng(i).random(shape) * 300).astype(dtype)
        elif fill == 2 and np.issubdtype(dtype, np.floating):
            frame = np.full(shape, rng.choice([np.nan, np.inf, -np.inf, 1e30]), dtype)
        else:
            frame = rng.choice([None, "frame", [[1, 2], [3]], b"\x00" * 10, 7, np.ones(shape)])
        for name, fn in (
            ("gate", lambda f: gate.judge(f)),
            ("follower", lambda f, i=i: follower.process(f, i * 0.05, i)),
        ):
            try:
                fn(frame)
            except Exception as exc:  # the finding: a frame that crashes the camera loop
                desc = getattr(frame, "shape", type(frame).__name__)
                problems.append(f"{name} on {desc} {getattr(frame, 'dtype', '')}: {exc!r}")
    return problems


def synthetic_page_model() -> Any:
    """A page model of a page drawn here (three lines of print), read by the real OCR."""
    import cv2

    from vision.ocr import best_engine
    from vision.page_model import build_page_model

    page = np.full((480, 640, 3), 255, np.uint8)
    for n, line in enumerate(["The quick brown fox", "jumps over the lazy", "dog and reads on"]):
        cv2.putText(page, line, (30, 100 + 90 * n), cv2.FONT_HERSHEY_SIMPLEX, 1.4, (0, 0, 0), 3)
    engine = best_engine()
    try:
        return build_page_model(page, engine)
    finally:
        engine.close()


def fuzz(runs: int, seed: int = 14, processes: int = 5, frames: int = 0) -> dict[str, Any]:
    """``runs`` CLI cases drawn by weight (``processes`` of them as real processes)."""
    rng = random.Random(seed)
    names = list(CASES)
    weights = [CASES[n][1] for n in names]
    counts: dict[str, int] = dict.fromkeys(names, 0)
    seconds: dict[str, float] = dict.fromkeys(names, 0.0)
    failures: list[dict[str, Any]] = []
    slowest = 0.0
    max_growth = 0.0
    codes: dict[int, int] = {}
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="fe-fuzz-") as tmp:
        ws = Workspace(Path(tmp))
        for n in range(runs):
            name = rng.choices(names, weights)[0]
            case_rng = random.Random(f"{seed}-{n}")
            outcome = CASES[name][0](case_rng, ws)
            counts[name] += 1
            seconds[name] += outcome.seconds
            codes[outcome.code] = codes.get(outcome.code, 0) + 1
            slowest = max(slowest, outcome.seconds)
            max_growth = max(max_growth, outcome.rss_growth_mb)
            if outcome.problems:
                failures.append(_failure(name, outcome))
            if n % 50 == 49:
                ws.clear()
        peak = []
        for n in range(processes):
            case_rng = random.Random(f"{seed}-process-{n}")
            argv = _process_case(case_rng, ws)
            outcome = check(run_process(argv, b"", ws.home), absolute_rss=True)
            peak.append(outcome.rss_growth_mb)
            counts["process"] = counts.get("process", 0) + 1
            if outcome.problems:
                failures.append(_failure("process", outcome))
        frame_problems: list[str] = []
        if frames:
            from vision.follow import Follower
            from vision.quality import QualityGate

            model = synthetic_page_model()
            frame_problems = fuzz_frames(rng, QualityGate(), Follower(model), frames)
    return {
        "runs": runs + processes,
        "frames": frames * 2,
        "by_command": counts,
        "mean_s_by_command": {k: round(seconds[k] / counts[k], 3) for k in names if counts[k]},
        "exit_codes": {str(k): v for k, v in sorted(codes.items())},
        "failures": len(failures) + len(frame_problems),
        "tracebacks": sum(1 for f in failures if any("traceback" in p for p in f["problems"])),
        "hangs": sum(1 for f in failures if any(p.startswith("took") for p in f["problems"])),
        "slowest_case_s": round(slowest, 2),
        "max_rss_growth_in_process_mb": round(max_growth, 1),
        "max_peak_rss_process_mb": round(max(peak, default=0.0), 1),
        "seconds": round(time.monotonic() - t0, 1),
        "first_failures": failures[:10],
        "frame_problems": frame_problems[:10],
    }


def _process_case(rng: random.Random, ws: Workspace) -> list[str]:
    pick = rng.randrange(3)
    if pick == 0:
        return ["read", _place(rng, ws, ".png", png_header(20000, 20000))]
    if pick == 1:
        return ["voice", "--wav", _place(rng, ws, ".wav", wav_bytes(48000, 2, 16, 48000 * 60, b""))]
    text = _text(rng, 2000).replace("\x00", "")
    return ["braille", text.encode("utf-8", "replace").decode("utf-8")]  # argv holds no lone \ud800


def _failure(name: str, outcome: Outcome) -> dict[str, Any]:
    return {
        "command": name,
        "argv": [a[:120] for a in outcome.argv],
        "code": outcome.code,
        "problems": outcome.problems,
        "stderr": outcome.err[-600:],
    }


def main(runs: int | None = None) -> dict[str, Any]:
    runs = runs or int(os.environ.get("FINGEREYE_FUZZ_RUNS", "10000"))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    result = fuzz(runs, processes=20, frames=500)
    result["load"] = Path("/proc/loadavg").read_text().split()[:3]
    return result


if __name__ == "__main__":
    print(json.dumps(main(int(sys.argv[1]) if len(sys.argv) > 1 else None), indent=2))
