"""Peak RSS and time of `fingereye` on the inputs of issue 14 that took the device down.

Each input is made here (a real 20000 x 20000 PNG of 1.2 MB, a 14-minute 48 kHz stereo WAV just
under the 15-minute cap, an hour-long one, a link to /dev/zero, 100k characters of braille...)
and run as a real process; the figure is the child's own peak RSS (wait4). Target: <= 300 MB.

usage: python -m benchmarks.hostile_rss
"""

from __future__ import annotations

import json
import os
import struct
import subprocess
import tempfile
import time
import wave
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.fuzz_cli import measured_command, peak_rss_mb, wav_bytes

ROOT = Path(__file__).resolve().parents[1]


def run(argv: list[str], home: Path, stdin: bytes = b"") -> dict[str, Any]:
    t0 = time.perf_counter()
    report = home.parent / "rss-report"
    with tempfile.TemporaryFile() as err:
        proc = subprocess.Popen(
            measured_command(["--home", str(home), *argv], report),
            stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=err, cwd=ROOT,
        )  # fmt: skip
        assert proc.stdin is not None
        proc.stdin.write(stdin)
        proc.stdin.close()
        code = proc.wait()
        err.seek(0)
        lines = err.read().decode("utf-8", "replace").splitlines()
    return {
        "exit": code,
        "peak_rss_mb": round(peak_rss_mb(report), 1),
        "seconds": round(time.perf_counter() - t0, 2),
        "stderr_lines": len(lines),
        "stderr": lines[-1][:160] if lines else "",
    }


def _wav(path: Path, seconds: float, rate: int = 48000, channels: int = 2) -> Path:
    rng = np.random.default_rng(1)
    block = (rng.normal(0, 300, (rate, channels))).astype("<i2").tobytes()
    with wave.open(str(path), "wb") as w:
        w.setnchannels(channels)
        w.setsampwidth(2)
        w.setframerate(rate)
        for _ in range(int(seconds)):
            w.writeframes(block)
    return path


def _header_png(path: Path, side: int) -> Path:
    import zlib

    def chunk(kind: bytes, data: bytes) -> bytes:
        crc = struct.pack(">I", zlib.crc32(kind + data))
        return struct.pack(">I", len(data)) + kind + data + crc

    ihdr = struct.pack(">IIBBBBB", side, side, 8, 2, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IEND", b""))
    return path


def main() -> dict[str, Any]:
    import cv2

    out: dict[str, Any] = {}
    with tempfile.TemporaryDirectory(prefix="fe-rss-") as tmp:
        d = Path(tmp)
        home = d / "home"
        big = d / "white-20000.png"
        pixels = np.full((20000, 20000), 255, np.uint8)
        cv2.imwrite(str(big), pixels)  # 0.4 MB, 400 MP
        del pixels
        out["png_20000x20000_real"] = {"file_mb": round(big.stat().st_size / 1e6, 2),
                                       **run(["read", str(big)], home)}  # fmt: skip
        out["png_header_60000x60000"] = run(["read", str(_header_png(d / "h.png", 60000))], home)
        page = d / "page.png"
        cv2.imwrite(str(page), np.full((3000, 4000, 3), 255, np.uint8))
        out["png_4000x3000_blank_page"] = run(["read", str(page)], home)
        small = d / "small.png"
        cv2.imwrite(str(small), np.full((300, 400, 3), 255, np.uint8))
        out["png_400x300_blank_page"] = run(["read", str(small)], home)
        zero = d / "zero.png"
        zero.symlink_to("/dev/zero")
        out["link_to_dev_zero"] = run(["read", str(zero)], home)
        fifo = d / "f.png"
        os.mkfifo(fifo)
        out["fifo"] = run(["read", str(fifo)], home)
        hour = d / "hour.wav"  # the header of an hour; the data a second
        hour.write_bytes(wav_bytes(48000, 2, 16, 48000 * 3600, b"\x00" * 4 * 48000))
        out["wav_header_1h_48k_stereo"] = run(["voice", "--wav", str(hour)], home)
        long_wav = _wav(d / "long.wav", 14 * 60)
        out["wav_14min_48k_stereo"] = {"file_mb": round(long_wav.stat().st_size / 1e6, 1),
                                       **run(["voice", "--wav", str(long_wav)], home)}  # fmt: skip
        long_wav.unlink()
        text = (" ".join(["The", "cat", "sat", "on", "42", "mats."] * 3000))[:100_000]
        out["braille_100k_chars"] = run(["braille", "-", "--json"], home, text.encode())
        out["glove_trace_rate_99999999999"] = run(
            ["glove", "stimulate", "--sim", "--text", "hi", "--trace-rate", "99999999999"], home
        )
    out["load"] = Path("/proc/loadavg").read_text().split()[:3]
    return out


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
