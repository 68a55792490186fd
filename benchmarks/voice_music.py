"""60 s of real music through the real listener (always listening): any action is a false one.

``tests/data/speech/music/``: two 30 s pieces of Pingus's game music (GPL-2+, rendered from the
Debian package's tracker modules; tests/data/README.md), played as the microphone would hear
them: as recorded, and levelled to the speech level of ``benchmarks.voice_rooms`` (RMS 3000).
Each run with the recogniser's speech gate (Silero's peak, the default) and without it.

usage: python -m benchmarks.voice_music
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
MUSIC = ROOT / "tests" / "data" / "speech" / "music"
PIECES = ("pingus-1.wav", "goin_march.wav")


def music() -> np.ndarray:
    from drivers.audio_in import read_recording

    return np.concatenate([read_recording(MUSIC / name) for name in PIECES])


def listen(samples: np.ndarray, gate: float | None) -> dict[str, object]:
    from app.voice.listener import VoiceListener
    from app.voice.recognizer import CommandRecognizer, Heard
    from drivers.audio_in import ArraySource

    recognizer = CommandRecognizer(speech_gate=gate)
    decided = []
    decode = recognizer.decode

    def counted(audio: np.ndarray, answers: bool = False):  # type: ignore[no-untyped-def]
        decision = decode(audio, answers)
        decided.append(decision)
        return decision

    recognizer.decode = counted  # type: ignore[method-assign]
    got: list[Heard] = []
    listener = VoiceListener(
        ArraySource(samples, realtime=False), got.append, recognizer=recognizer,
        always_listening=True,
    )  # fmt: skip
    cpu = time.process_time()
    listener.start()
    listener.join(900)
    listener.close()
    return {
        "seconds": round(len(samples) / 16000, 1),
        "actions": [h.text for h in got],
        "decodes": len(decided),
        "cpu_s": round(time.process_time() - cpu, 2),
    }


def main() -> dict[str, object]:
    from app.voice.recognizer import SPEECH_GATE

    raw = music()
    levelled = raw.astype(np.float64) * 3000.0 / np.sqrt(np.mean(raw.astype(np.float64) ** 2))
    inputs = {
        "as recorded": raw,
        "speech level": np.clip(np.round(levelled), -32768, 32767).astype(np.int16),
    }
    result: dict[str, object] = {"benchmark": "voice_music"}
    for name, samples in inputs.items():
        for gate in (SPEECH_GATE, None):
            result[f"{name}, gate {gate}"] = listen(samples, gate)
    result["loadavg"] = Path("/proc/loadavg").read_text().split()[:3]
    result["utc"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    print(json.dumps(result, indent=1))
    return result


if __name__ == "__main__":
    main()
