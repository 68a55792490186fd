"""Voice command latency: from the end of speech in the audio to the command callback.

Recordings are played through the microphone's simulated twin in real time (20 ms blocks, as a
sound card delivers them) into the always-listening :class:`VoiceListener`; the clock starts at
the moment the last speech sample was captured and stops when ``on_command`` runs. Target:
<= 150 ms. Two sets: the shared real recordings (end of speech: the last 10 ms frame within 25 dB
of the loudest) and espeak-ng phrases (exact: the last non-silent sample; the listener expects
an answer, as the set holds "yes" and "no").

Besides the wall-clock latency, which load inflates, each set reports parts that do not depend
on it: ``audio_waited_*`` (audio captured after the end before the command came: hang-over and
block size) and ``decode_cpu_*`` (the CPU time of the decode behind each command; it starts
40 ms into the pause, so ``decode_cpu_after_end_median_ms`` is all of it).

usage: python -m benchmarks.voice_latency
"""

from __future__ import annotations

import json
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
COMMANDS = ROOT / "tests" / "data" / "speech" / "commands"
PHRASES = ["stop", "up", "no", "yes", "braille", "intensity up", "level five", "next"]
TARGET_MS = 150.0


def _read(path: Path) -> np.ndarray:
    from drivers.audio_in import read_recording

    return read_recording(path)


def _speech_end(samples: np.ndarray, exact: bool) -> int:
    if exact:
        loud = np.nonzero(np.abs(samples.astype(np.int32)) > 0.01 * np.abs(samples).max())[0]
        return int(loud[-1]) + 1
    frames = samples[: len(samples) // 160 * 160].astype(np.float64).reshape(-1, 160)
    energy_db = 10 * np.log10((frames**2).mean(axis=1) + 1)
    speech = np.nonzero(energy_db > energy_db.max() - 25)[0]
    return int(speech[-1] + 1) * 160


def _espeak(text: str, folder: Path) -> np.ndarray:
    path = folder / (text.replace(" ", "_") + ".wav")
    subprocess.run(["espeak-ng", "-w", str(path), text], check=True, timeout=30)
    return _read(path)


def _measure(clips: list[np.ndarray], exact: bool, answers: bool = False) -> dict[str, object]:
    from app.voice.listener import VoiceListener
    from drivers.audio_in import ArraySource

    rng = np.random.default_rng(0)
    gap = 16000  # one second between commands
    parts, ends = [rng.normal(0, 30, gap)], []
    position = gap
    for clip in clips:
        ends.append(position + _speech_end(clip, exact))
        parts += [clip.astype(np.float64), rng.normal(0, 30, gap)]
        position += len(clip) + gap
    stream = np.clip(np.concatenate(parts), -32768, 32767).astype(np.int16)
    called: list[tuple[float, str]] = []
    heard_at_sample: list[int] = []  # how much audio had been captured when the command came
    source = ArraySource(stream, block_s=0.02, realtime=True)

    def on_command(heard: object) -> None:
        called.append((time.monotonic(), heard.text))  # type: ignore[attr-defined]
        heard_at_sample.append(source.position)

    listener = VoiceListener(source, on_command, always_listening=True)
    listener.expect_answer(answers)  # "yes" and "no" are only heard while a question waits
    listener.start()
    listener.join(len(stream) / 16000 + 10)
    listener.close()
    assert source.started_at is not None
    timings = listener.decode_timings  # one per delivered command, in order
    latencies, waits, after_ms, after_cpu_ms = [], [], [], []
    for i, end in enumerate(ends):
        t_end = source.started_at + end / 16000
        t_next = source.started_at + (ends[i + 1] if i + 1 < len(ends) else len(stream)) / 16000
        hits = [k for k, (t, _) in enumerate(called) if t_end - 0.5 <= t < t_next - 0.5]
        if hits:
            latencies.append((called[hits[0]][0] - t_end) * 1000)
            waits.append((heard_at_sample[hits[0]] - end) / 16)
            timing = timings[hits[0]]
            # the decode's wall time after the end of speech, and its CPU time scaled to that
            # share of its run (the decode runs on one thread, so CPU <= wall)
            wall = max(1e-9, timing.finished_at - timing.started_at)
            after = max(0.0, timing.finished_at - max(timing.started_at, t_end))
            after_ms.append(after * 1000)
            after_cpu_ms.append(timing.cpu_ms * after / wall)
    lat = np.array(latencies) if latencies else np.array([np.nan])
    return {
        "commands": len(clips),
        "acted_on": len(latencies),
        "median_ms": round(float(np.median(lat)), 1),
        "p95_ms": round(float(np.percentile(lat, 95)), 1),
        "max_ms": round(float(lat.max()), 1),
        "within_target": int((lat <= TARGET_MS).sum()),
        "latencies_ms": [round(v, 1) for v in latencies],
        # the audio captured after the end of speech before the command came (the hang-over
        # and block granularity, 20 ms): the part of the latency that does not depend on load
        "audio_waited_median_ms": round(float(np.median(waits)), 1) if waits else None,
        "audio_waited_ms": [round(v, 1) for v in waits],
        # the decode behind each command: its wall time after the end of speech, and the CPU
        # share of it (load inflates the wall time, not the CPU time)
        "decode_after_end_median_ms": round(float(np.median(after_ms)), 1) if after_ms else None,
        "decode_cpu_after_end_median_ms": (
            round(float(np.median(after_cpu_ms)), 1) if after_cpu_ms else None
        ),
        "decode_cpu_median_ms": (
            round(float(np.median([t.cpu_ms for t in timings])), 1) if timings else None
        ),
        "heard": [text for _, text in called],
    }


def main() -> dict:
    real = [_read(sorted((COMMANDS / w).glob("*.wav"))[0]) for w in sorted(
        p.name for p in COMMANDS.iterdir()
    )]  # fmt: skip
    result: dict[str, object] = {"target_ms": TARGET_MS, "recordings": _measure(real, False)}
    if shutil.which("espeak-ng"):
        with tempfile.TemporaryDirectory() as tmp:
            clips = [_espeak(p, Path(tmp)) for p in PHRASES]
        result["espeak"] = _measure(clips, True, answers=True)
    return result


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
