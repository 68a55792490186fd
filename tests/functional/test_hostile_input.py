"""Hostile and unlucky input through the real CLI: one line on stderr, the documented exit code.

Each test is one defect of issue 14 found with a real input: a name that is not UTF-8, a FIFO or
a device where a file was expected, an image whose header claims billions of pixels, a WAV cut
short or with rate 0, a profile nested 5000 deep, a limit of 1e400, an export over a device.
"""

from __future__ import annotations

import os
import shutil
import stat
import struct
import subprocess
import sys
import time
import zlib
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np
import pytest

from tests.cli_helpers import Run, fingereye

PIN = "739146"


def one_line(run: Run) -> str:
    """The run's stderr, asserted to be exactly one line and no traceback."""
    assert "Traceback" not in run.err and "Logging error" not in run.err, run.err
    lines = run.err.splitlines()
    assert len(lines) == 1, run.err
    return lines[0]


def png_header(width: int, height: int) -> bytes:
    """A PNG of only its header (IHDR + IEND): it claims a size and holds no pixels."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (
            struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
        )

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IEND", b"")


def wav_bytes(rate: int, channels: int, frames_claimed: int, data: bytes) -> bytes:
    block = channels * 2
    fmt = struct.pack("<HHIIHH", 1, channels, rate, rate * block, block, 16)
    return (
        b"RIFF" + struct.pack("<I", 36 + len(data)) + b"WAVE" + b"fmt " + struct.pack("<I", 16)
        + fmt + b"data" + struct.pack("<I", frames_claimed * block) + data
    )  # fmt: skip


def page_png(path: Path, width: int = 400, height: int = 200) -> Path:
    img = np.full((height, width, 3), 255, np.uint8)
    cv2.putText(img, "Hello there", (20, 100), cv2.FONT_HERSHEY_SIMPLEX, 1.5, (0, 0, 0), 3)
    cv2.imwrite(str(path), img)
    return path


@pytest.fixture
def umask_000() -> Iterator[None]:
    old = os.umask(0)
    try:
        yield
    finally:
        os.umask(old)


# --- names that are not UTF-8 ------------------------------------------------------------------

NOT_UTF8 = os.fsdecode(b"no\xff.png")  # as Python holds such a name: a surrogate escape


@pytest.mark.parametrize(
    "args",
    [
        ("read", NOT_UTF8),
        ("voice", "--wav", os.fsdecode(b"no\xff.wav")),
        ("profiles", "import", os.fsdecode(b"no\xff.toml")),
    ],
)
def test_a_name_that_is_not_utf8_gives_one_readable_line(
    args: tuple[str, ...], fe_home: Path
) -> None:
    run = fingereye(*args)
    assert run.code == 5
    assert "\\xff" in one_line(run)  # the byte is shown, not dropped or mangled
    log = (fe_home / "logs" / "fingereye.log").read_text(encoding="utf-8")
    assert "\\xff" in log  # the log has the error too, and no "Logging error"


def test_a_garbage_file_named_not_utf8_in_a_folder_named_not_utf8(tmp_path: Path) -> None:
    folder = Path(os.fsdecode(bytes(tmp_path) + b"/d\xfe"))
    folder.mkdir()
    bad = folder / NOT_UTF8
    bad.write_bytes(b"not an image")
    run = fingereye("read", str(bad))
    assert run.code == 5
    line = one_line(run)
    assert "\\xfe" in line and "\\xff" in line and "cannot be decoded" in line


def test_glove_trace_to_a_name_that_is_not_utf8_in_a_missing_folder(tmp_path: Path) -> None:
    trace = os.fsdecode(bytes(tmp_path) + b"/missing\xff/t.csv")
    run = fingereye("glove", "stimulate", "--sim", "--text", "a", "--trace", trace)
    assert run.code in (1, 5)
    assert "Logging error" not in run.err and "Traceback" not in run.err
    assert len(run.err.splitlines()) == 1


# --- FIFOs, devices and links to them ----------------------------------------------------------


@pytest.mark.parametrize(
    "make, kind",
    [
        (lambda p: os.mkfifo(p), "a FIFO"),
        (lambda p: os.symlink("/dev/zero", p), "a device"),
        (lambda p: os.symlink("/dev/null", p), "a device"),
    ],
)
@pytest.mark.parametrize(
    "command, name",
    [(("read",), "page.png"), (("voice", "--wav"), "rec.wav"), (("voice", "--wav"), "rec.raw"),
     (("profiles", "import"), "p.toml")],
)  # fmt: skip
def test_only_regular_files_are_read(
    tmp_path: Path, make, kind: str, command: tuple[str, ...], name: str
) -> None:  # type: ignore[no-untyped-def]
    target = tmp_path / name
    make(target)
    t0 = time.monotonic()
    run = fingereye(*command, str(target), timeout=60)  # a FIFO blocked forever before
    assert run.code == 5
    assert (
        one_line(run) == f"fingereye: {target} is {kind}, not a regular file: only files are read"
    )
    assert time.monotonic() - t0 < 60


def test_a_link_to_a_regular_file_is_still_read(tmp_path: Path) -> None:
    real = page_png(tmp_path / "real.png")
    link = tmp_path / "link.png"
    link.symlink_to(real)
    run = fingereye("read", str(link), "--json")
    assert run.code == 0, run.err
    assert "Hello" in run.json()["text"]


# --- image sizes, from the header before decoding ----------------------------------------------


@pytest.mark.parametrize("side", [20000, 60000])
def test_an_image_claiming_too_many_pixels_is_refused_before_decoding(
    tmp_path: Path, side: int
) -> None:
    img = tmp_path / "huge.png"
    img.write_bytes(png_header(side, side))
    t0 = time.monotonic()
    run = fingereye("read", str(img), timeout=60)
    assert run.code == 5
    line = one_line(run)
    assert f"{side} x {side} pixels" in line
    assert "18 MP limit" in line and "--max-pixels" in line and "FINGEREYE_MAX_PIXELS" in line
    assert time.monotonic() - t0 < 60  # 20000 x 20000 took 845 s and 7.16 GB before


def test_the_pixel_limit_is_said_and_can_be_lowered_or_raised(tmp_path: Path) -> None:
    img = page_png(tmp_path / "page.png", 400, 200)  # 80,000 pixels
    run = fingereye("read", str(img), "--max-pixels", "50000")
    assert run.code == 5
    assert "400 x 200 pixels" in one_line(run) and "0.05 MP limit" in run.err
    run = fingereye("read", str(img), env={"FINGEREYE_MAX_PIXELS": "50000"})
    assert run.code == 5 and "0.05 MP limit" in run.err
    run = fingereye("read", str(img), "--max-pixels", "100000", "--json")
    assert run.code == 0, run.err
    assert "Hello" in run.json()["text"]


# --- C decoders' own warnings become our one line ----------------------------------------------


def test_a_png_of_only_its_header_gives_one_line(tmp_path: Path) -> None:
    img = tmp_path / "header-only.png"
    img.write_bytes(png_header(100, 100))
    run = fingereye("read", str(img))
    assert run.code == 5
    line = one_line(run)
    assert line.startswith(f"fingereye: {img} cannot be decoded")
    assert " is cannot " not in line and "[ WARN" not in line


def test_a_truncated_tiff_gives_one_line(tmp_path: Path) -> None:
    from PIL import Image

    full = tmp_path / "full.tif"  # Pillow writes the directory first: libtiff finds it, then
    Image.fromarray(np.full((300, 300, 3), 200, np.uint8)).save(full)  # runs out of strips
    cut = tmp_path / "cut.tif"
    cut.write_bytes(full.read_bytes()[: full.stat().st_size // 3])
    run = fingereye("read", str(cut))
    assert run.code == 5
    line = one_line(run)  # libtiff printed three lines of its own before
    assert line.startswith(f"fingereye: {cut} cannot be decoded (TIFFReadDirectory")


def test_a_bit_flipped_jpeg_reads_with_one_warning_line(tmp_path: Path) -> None:
    good = page_png(tmp_path / "p.png", 600, 300)
    jpg = tmp_path / "p.jpg"
    cv2.imwrite(str(jpg), cv2.imread(str(good)), [cv2.IMWRITE_JPEG_QUALITY, 95])
    data = bytearray(jpg.read_bytes())
    for i in range(len(data) // 2, len(data) - 10, 97):  # flip bits in the entropy-coded data
        data[i] ^= 0x5A
    jpg.write_bytes(bytes(data))
    run = fingereye("read", str(jpg))
    assert run.code in (0, 5)
    line = one_line(run)
    if run.code == 0:  # libjpeg decoded what it could: said on our one line, not its own
        assert line.startswith("fingereye: warning: the image is damaged")
    else:
        assert "cannot be decoded" in line


# --- exit 5 for bad input ----------------------------------------------------------------------


def test_a_300_character_name_is_bad_input(tmp_path: Path) -> None:
    run = fingereye("read", str(tmp_path / ("a" * 300 + ".png")))
    assert run.code == 5
    line = one_line(run)
    assert "File name too long" in line and len(line) < 300


def test_a_file_under_something_that_is_not_a_folder_is_bad_input(tmp_path: Path) -> None:
    (tmp_path / "plain").write_text("x")
    run = fingereye("read", str(tmp_path / "plain" / "page.png"))
    assert run.code == 5
    assert "Not a directory" in one_line(run)


@pytest.mark.skipif(
    os.geteuid() != 0 or shutil.which("setpriv") is None, reason="needs root to drop to nobody"
)
def test_a_file_in_an_unreadable_folder_is_bad_input(tmp_path: Path) -> None:
    # Root reads every folder: the command runs as nobody, as an ordinary user would.
    locked = tmp_path / "locked"
    locked.mkdir()
    page_png(locked / "page.png")
    locked.chmod(0)
    tmp_path.chmod(0o755)
    home = Path(f"/tmp/fe-nobody-{os.getpid()}")
    try:
        proc = subprocess.run(
            ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", sys.executable,
             "-m", "app", "--home", str(home), "read", str(locked / "page.png")],
            capture_output=True, text=True, timeout=60, stdin=subprocess.DEVNULL,
            cwd=Path(__file__).resolve().parents[2],
        )  # fmt: skip
    finally:
        locked.chmod(0o700)
        shutil.rmtree(home, ignore_errors=True)
    assert proc.returncode == 5, proc.stderr
    assert proc.stderr.splitlines() == [
        f"fingereye: cannot read {locked}/page.png: Permission denied"
    ]


def test_a_truncated_wav_reads_what_it_holds(tmp_path: Path) -> None:
    wav = tmp_path / "cut.wav"
    wav.write_bytes(wav_bytes(16000, 1, 16000, b"\x01\x00" * 100 + b"\x01"))  # mid-sample
    run = fingereye("voice", "--wav", str(wav), "--json")
    assert run.code == 0, run.err  # "buffer size must be a multiple of element size" before
    assert run.json() == {"commands": []}
    assert run.err == ""


@pytest.mark.parametrize(
    "rate, channels, frames, message",
    [
        (0, 1, 100, "a sample rate of 0 Hz is outside 4000-384000"),
        (48000, 2, 48000 * 3600, "is 60.0 minutes long, over the 15-minute limit"),
        (16000, 0, 100, "is not a WAV file"),
    ],
)
def test_wav_headers_out_of_range_are_bad_input(
    tmp_path: Path, rate: int, channels: int, frames: int, message: str
) -> None:
    wav = tmp_path / "bad.wav"
    wav.write_bytes(wav_bytes(rate, channels, frames, b"\x00" * 4000))
    run = fingereye("voice", "--wav", str(wav))
    assert run.code == 5
    assert message in one_line(run)


def test_a_profile_nested_5000_deep_is_bad_input(tmp_path: Path) -> None:
    toml = tmp_path / "deep.toml"
    toml.write_text('format = 1\n[profile]\nname = "a"\nx = ' + "[" * 5000 + "]" * 5000 + "\n")
    run = fingereye("profiles", "import", str(toml))
    assert run.code == 5
    assert one_line(run) == "fingereye: not a profile: nested deeper than Python can read"


@pytest.mark.parametrize("setting", ["intensity_ma", "reading_speed_wpm"])
def test_a_400_digit_number_in_a_profile_is_bad_input(tmp_path: Path, setting: str) -> None:
    toml = tmp_path / "big.toml"
    toml.write_text(f'format = 1\n[profile]\nname = "a"\n{setting} = {"9" * 400}\n')
    run = fingereye("profiles", "import", str(toml))
    assert run.code == 5
    assert one_line(run) == f"fingereye: {setting} a 400-digit number is outside its range"


# --- long values are cut in messages -----------------------------------------------------------


def test_a_huge_voice_name_is_not_echoed_back_whole(tmp_path: Path) -> None:
    toml = tmp_path / "voice.toml"
    toml.write_text(f'format = 1\n[profile]\nname = "a"\nspeech_voice = "{"x" * 500_000}"\n')
    run = fingereye("profiles", "import", str(toml))
    assert run.code == 5
    line = one_line(run)
    assert line.startswith("fingereye: speech_voice 'xxxx") and "(500002 characters)" in line
    assert len(line) < 300
    toml.write_text(f'format = 1\n[profile]\nname = "a"\nspeech_voice = "{"x" * 10_000_000}"\n')
    run = fingereye("profiles", "import", str(toml))
    assert run.code == 5
    assert "more than the 1.0 MB a profile file may be" in one_line(run)


# --- numbers finite and in range; JSON never Infinity ------------------------------------------


def _pin(home: Path) -> None:
    assert fingereye("sessions", "pin", "--pin-stdin", stdin=PIN + "\n").code == 0


@pytest.mark.parametrize("value", ["1e400", "inf", "nan", "-5", "0", "100000"])
def test_limits_must_be_finite_minutes_in_range(fe_home: Path, value: str) -> None:
    _pin(fe_home)
    run = fingereye(
        "sessions", "limits", "--user", "ana", "--max-session-min", value, "--pin-stdin",
        stdin=PIN + "\n",
    )  # fmt: skip
    assert run.code == 5
    assert "at most 1440" in one_line(run)
    run = fingereye("sessions", "limits", "--user", "ana", "--json", "--pin-stdin", stdin=PIN)
    assert run.code == 0 and run.json()["limits"] is None  # nothing was stored


def test_json_never_prints_infinity_even_for_a_limit_stored_so(fe_home: Path) -> None:
    _pin(fe_home)
    run = fingereye(
        "sessions", "limits", "--user", "ana", "--max-session-min", "30", "--pin-stdin",
        stdin=PIN + "\n",
    )  # fmt: skip
    assert run.code == 0, run.err
    import sqlite3

    with sqlite3.connect(fe_home / "data" / "fingereye.sqlite3") as conn:  # as 1e400 was stored
        conn.execute("UPDATE usage_limits SET max_session_s = 1e999 WHERE user = 'ana'")
    run = fingereye("sessions", "limits", "--user", "ana", "--json", "--pin-stdin", stdin=PIN)
    assert run.code == 0, run.err
    assert "Infinity" not in run.out and "NaN" not in run.out
    assert run.json()["limits"]["max_session_s"] is None


def test_glove_trace_rate_out_of_range_is_bad_input() -> None:
    run = fingereye("glove", "stimulate", "--sim", "--text", "hi", "--trace-rate", "99999999999")
    assert run.code == 5
    assert one_line(run) == "fingereye: trace rate must be 100000-1000000 Hz"


# --- outputs only over regular files, 0600 whatever the umask ----------------------------------


@pytest.mark.parametrize("kind", ["fifo", "link", "folder"])
def test_export_refuses_anything_but_a_regular_file(
    fe_home: Path, tmp_path: Path, kind: str
) -> None:
    _pin(fe_home)
    out = tmp_path / "out.csv"
    if kind == "fifo":
        os.mkfifo(out)
    elif kind == "link":
        (tmp_path / "elsewhere.csv").write_text("keep me")
        out.symlink_to(tmp_path / "elsewhere.csv")
    else:
        out.mkdir()
    before = os.lstat(out).st_mode
    run = fingereye("sessions", "export", "--csv", "--out", str(out), "--pin-stdin", stdin=PIN)
    assert run.code == 5
    assert "only a new path or a regular file is written" in one_line(run)
    assert os.lstat(out).st_mode == before  # still the FIFO, link or folder it was
    if kind == "link":
        assert (tmp_path / "elsewhere.csv").read_text() == "keep me"


def test_export_over_a_regular_file_is_atomic_and_private(
    fe_home: Path, tmp_path: Path, umask_000: None
) -> None:
    _pin(fe_home)
    out = tmp_path / "out.csv"
    out.write_text("old")
    out.chmod(0o666)
    run = fingereye("sessions", "export", "--csv", "--out", str(out), "--pin-stdin", stdin=PIN)
    assert run.code == 0, run.err
    assert out.read_text().startswith("record,session_id")
    assert stat.S_IMODE(out.stat().st_mode) == 0o600
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]  # no temporary left


def test_files_with_a_persons_data_are_0600_under_umask_000(
    fe_home: Path, tmp_path: Path, umask_000: None
) -> None:
    assert fingereye("profiles", "create", "ana").code == 0
    toml = tmp_path / "ana.toml"
    run = fingereye("profiles", "export", "ana", str(toml))
    assert run.code == 0, run.err
    assert stat.S_IMODE(toml.stat().st_mode) == 0o600
    assert "ana" in toml.read_text()
    log = fe_home / "logs" / "fingereye.log"
    assert stat.S_IMODE(log.stat().st_mode) == 0o600
    for db in (fe_home / "data").glob("fingereye.sqlite3*"):  # the database, -wal and -shm
        assert stat.S_IMODE(db.stat().st_mode) == 0o600, db.name


def test_a_log_left_0644_by_an_older_version_becomes_0600(fe_home: Path) -> None:
    log = fe_home / "logs" / "fingereye.log"
    log.parent.mkdir(parents=True)
    log.write_text("old line\n")
    log.chmod(0o644)
    fingereye("read", str(fe_home / "missing.png"))
    assert stat.S_IMODE(log.stat().st_mode) == 0o600
    assert log.read_text().startswith("old line\n")


def test_profile_export_refuses_a_fifo(fe_home: Path, tmp_path: Path) -> None:
    assert fingereye("profiles", "create", "ana").code == 0
    out = tmp_path / "ana.toml"
    os.mkfifo(out)
    run = fingereye("profiles", "export", "ana", str(out), timeout=60)
    assert run.code == 5
    assert "is not a regular file" in one_line(run)
    assert stat.S_ISFIFO(os.lstat(out).st_mode)


# --- braille in linear time --------------------------------------------------------------------


def test_braille_of_100k_characters_is_linear_not_quadratic() -> None:
    text = " ".join(["The", "cat", "sat", "on", "42", "mats."] * 3000)[:100_000]
    t0 = time.monotonic()
    run = fingereye("braille", "-", "--json", stdin=text, timeout=120)
    took = time.monotonic() - t0
    assert run.code == 0, run.err
    doc = run.json()
    assert len(doc["words"]) == len(text.split())
    assert doc["words"][0] == {
        "text": "The", "braille": "⠠⠮", "cells": [32, 46], "line": 1, "start": 0
    }  # fmt: skip
    assert took < 100  # > 120 s before; about 2-3 s now (the bound is for a loaded machine)


def test_braille_refuses_more_than_its_limit_with_one_line() -> None:
    run = fingereye("braille", "-", stdin="a" * 200_001)
    assert run.code == 5
    assert one_line(run) == "fingereye: the text is over 200000 characters: translate it in parts"


@pytest.mark.parametrize("command", ["read", "glove"])
def test_speech_and_trace_outputs_refuse_a_fifo(tmp_path: Path, command: str) -> None:
    out = tmp_path / "out.wav"
    os.mkfifo(out)
    if command == "read":
        args = ["read", str(page_png(tmp_path / "p.png")), "--wav", str(out)]
    else:
        args = ["glove", "stimulate", "--sim", "--text", "a", "--trace", str(out)]
    run = fingereye(*args, timeout=60)  # writing into a FIFO nobody reads blocked forever
    assert run.code == 5
    assert "only a new path or a regular file is written" in one_line(run)
    assert stat.S_ISFIFO(os.lstat(out).st_mode)


def test_a_wav_whose_chunk_runs_past_its_end_is_bad_input(tmp_path: Path) -> None:
    # Found by benchmarks/fuzz_cli (4 of 10,020 runs): Python's chunk reader raised a bare
    # RuntimeError, "fingereye: unexpected RuntimeError" and exit 1.
    wav = tmp_path / "f.WAV"
    wav.write_bytes(
        b"RIFF$\x00\x00\x00WAVEfmt\x00\x10\x00\x00\x00\x01\x00\x01\x00\x00\x00\x00\x80\x00\x00"
        b'"\x00\x02\x08\x10\x00f!ta\xfe\xdf\xff\xff'
    )
    run = fingereye("voice", "--wav", str(wav))
    assert run.code == 5
    assert one_line(run) == f"fingereye: {wav} is not a WAV file: a chunk runs past its end"
