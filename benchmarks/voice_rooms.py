"""Voice commands from many speakers in real rooms: every real clip, clean and in real noise.

Every real command clip of ``tests/data/speech`` (the one-speaker ``commands/`` set and the six
other speakers of ``speakers/``), levelled to the same speech level and padded with 0.5 s of a
quiet room, is decoded clean and mixed with each real noise (``noise/``: dishes, running tap,
exercise bike, train, typing) at 20, 10 and 5 dB SNR (speech power over its loud frames against
the noise's mean power), one decoder per condition as in the app. "on" and "off" are not
commands: they must give nothing. "yes"/"no" are decoded as while a question waits.

Speakers are split: ``TUNE`` were used to choose settings, ``HELD_APART`` only to report.

Also: streams (the held-apart clips one after another with 1.5-2.5 s of the noise between them,
as always-listening hears a room), noise alone (every noise, 4 s pieces), digital silence, and
out-of-vocabulary speech (``long/jfk.wav``, clean and noisy): any action there is a false one.

Per speaker / word / SNR: right, wrong action, rejected. ``stop_as_resume`` counts any "stop"
heard as resume or a raise; ``unsafe_wrong`` any wrong action that resumes or raises.

usage: python -m benchmarks.voice_rooms [--detector NAME] [--quick] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import time
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SPEECH = ROOT / "tests" / "data" / "speech"
SNRS_DB = (20, 10, 5)
# the one-speaker set ("ros") and two of the six others tuned on; the other four never
TUNE = ("ros", "4fd1443e", "8fe67225")
HELD_APART = ("893705bb", "c7dc7278", "am02", "am08")
NOT_COMMANDS = ("on", "off")
ANSWER_WORDS = ("yes", "no")
RAISES = {"resume", "intensity_step+1"}
LEVEL_RMS = 3000.0  # the loud frames of every clip are levelled to this (about -20 dBFS)
PAD_S = 0.5


@dataclass(frozen=True)
class Clip:
    word: str
    speaker: str
    name: str
    audio: np.ndarray  # levelled, padded, float64

    @property
    def expected(self) -> str | None:
        from app.voice.commands import action_for

        if self.word in NOT_COMMANDS:
            return None
        action = action_for(self.word)
        assert action is not None, self.word
        return key(action)


def key(action: object) -> str:
    """One string per distinct action: "stop", "intensity_step+1", "navigate:left", ..."""
    name = action.action  # type: ignore[attr-defined]
    args = action.args()  # type: ignore[attr-defined]
    if "step" in args:
        return f"{name}{args['step']:+d}"
    if args:
        return name + ":" + ":".join(str(v) for v in args.values())
    return name


def speaker_of(path: Path) -> str:
    if path.parent.parent.name == "commands":
        return "ros"
    stem = path.stem
    if stem.startswith("audiomnist_"):
        return "am" + stem.split("_")[2]
    return stem.split("_nohash")[0].split("_")[-1]


def _loud_power(x: np.ndarray) -> float:
    frames = x[: len(x) // 160 * 160].reshape(-1, 160)
    energy = (frames**2).mean(axis=1)
    loud = energy[energy > energy.max() / 10**2.5]  # within 25 dB of the loudest frame
    return float(loud.mean())


def quiet(seconds: float, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).normal(0, 20, int(16000 * seconds))


def load_clips() -> list[Clip]:
    from drivers.audio_in import read_recording

    clips = []
    for i, path in enumerate(sorted(SPEECH.glob("*/*/*.wav"))):
        if path.parent.parent.name not in ("commands", "speakers"):
            continue
        x = read_recording(path).astype(np.float64)
        x *= LEVEL_RMS / np.sqrt(_loud_power(x))
        x = np.concatenate([quiet(PAD_S, i), x, quiet(PAD_S, i + 1000)])
        clips.append(Clip(path.parent.name, speaker_of(path), path.name, x))
    return clips


def load_noises() -> dict[str, np.ndarray]:
    from drivers.audio_in import read_recording

    return {
        p.stem: read_recording(p).astype(np.float64) for p in sorted(SPEECH.glob("noise/*.wav"))
    }


def mix(speech: np.ndarray, noise: np.ndarray, snr_db: float, offset: int) -> np.ndarray:
    """``speech`` with a piece of ``noise`` (looped) at ``snr_db`` below its loud frames."""
    reps = int(np.ceil((offset + len(speech)) / len(noise))) + 1
    piece = np.tile(noise, reps)[offset : offset + len(speech)]
    gain = np.sqrt(_loud_power(speech) / 10 ** (snr_db / 10) / max(1e-9, float(np.mean(piece**2))))
    return speech + gain * piece


def to_int16(x: np.ndarray) -> np.ndarray:
    return np.clip(np.round(x), -32768, 32767).astype(np.int16)


class Decoder:
    """One condition's decoding: a recogniser for the condition, a fresh endpointer per input."""

    def __init__(self, detector: str | None, **endpoint: object) -> None:
        from app.voice.recognizer import CommandRecognizer

        self.recognizer = CommandRecognizer()
        self.detector = detector
        self.endpoint = endpoint
        self.cpu_s = 0.0
        self.decisions: list[list[object]] = []  # every utterance's decision, for tuning
        decode = self.recognizer.decode

        def recorded(samples: np.ndarray, answers: bool = False) -> object:
            d = decode(samples, answers)
            self.decisions.append(
                [d.text, _r(d.margin), _r(d.runner_up_gap), _r(d.stop_gap), d.action is not None]
            )
            return d

        self.recognizer.decode = recorded  # type: ignore[method-assign]

    def __call__(self, samples: np.ndarray, answers: bool = False) -> list:
        from app.voice.endpoint import Endpointer
        from app.voice.recognizer import decode_audio

        ep = Endpointer(detector=self.detector, **self.endpoint)  # type: ignore[arg-type]
        cpu = time.process_time()
        self.decisions = []
        heard = decode_audio(to_int16(samples), self.recognizer, ep, answers=answers)
        self.cpu_s += time.process_time() - cpu
        return heard


def _r(x: float) -> float | None:
    return None if not np.isfinite(x) else round(float(x), 4)


def judge(clip: Clip, heard: list) -> str:
    keys = [key(h.action) for h in heard]
    if not keys:
        return "rejected" if clip.expected is not None else "right"
    if keys == [clip.expected]:
        return "right"
    return "wrong"


def _tally(rows: list[dict], field: str) -> dict[str, dict[str, int]]:
    out: dict[str, dict[str, int]] = defaultdict(lambda: {"right": 0, "wrong": 0, "rejected": 0})
    for row in rows:
        out[str(row[field])][row["result"]] += 1
    return dict(sorted(out.items()))


def single_clips(
    clips: list[Clip], noises: dict[str, np.ndarray], detector: str | None, **endpoint: object
) -> tuple[list[dict], float]:
    rows = []
    conditions: list[tuple[str, float | None]] = [("clean", None)]
    conditions += [(n, s) for s in SNRS_DB for n in noises]
    cpu = 0.0
    for noise_name, snr in conditions:
        decode = Decoder(detector, **endpoint)
        for i, clip in enumerate(clips):
            audio = clip.audio
            if snr is not None:
                audio = mix(audio, noises[noise_name], snr, offset=7919 * i)
            heard = decode(audio, answers=clip.word in ANSWER_WORDS)
            keys = [key(h.action) for h in heard]
            rows.append(
                {
                    "speaker": clip.speaker,
                    "split": "held" if clip.speaker in HELD_APART else "tune",
                    "word": clip.word,
                    "file": clip.name,
                    "noise": noise_name,
                    "snr": "clean" if snr is None else snr,
                    "heard": [h.text for h in heard],
                    "decisions": decode.decisions,
                    "result": judge(clip, heard),
                    "unsafe": any(k in RAISES for k in keys) and clip.expected not in keys,
                    "stop_as_resume": clip.word == "stop" and any(k in RAISES for k in keys),
                }
            )
        cpu += decode.cpu_s
    return rows, cpu


def summary(rows: list[dict]) -> dict[str, object]:
    def part(sel: list[dict]) -> dict[str, object]:
        n = len(sel)
        if not n:
            return {}
        counts = {r: sum(x["result"] == r for x in sel) for r in ("right", "wrong", "rejected")}
        return {
            "of": n,
            **counts,
            "right_pct": round(100 * counts["right"] / n, 1),
            "wrong_pct": round(100 * counts["wrong"] / n, 1),
            "unsafe_wrong": sum(x["unsafe"] for x in sel),
            "stop_as_resume": sum(x["stop_as_resume"] for x in sel),
        }

    out: dict[str, object] = {}
    for split in ("held", "tune"):
        by_snr = {}
        for snr in ("clean", *SNRS_DB):
            sel = [r for r in rows if r["split"] == split and r["snr"] == snr]
            commands = [r for r in sel if r["word"] not in NOT_COMMANDS]
            stops = [r for r in sel if r["word"] == "stop"]
            oov = [r for r in sel if r["word"] in NOT_COMMANDS]
            by_snr[str(snr)] = {
                "commands": part(commands),
                "stop_acted_on": f"{sum(r['result'] == 'right' for r in stops)}/{len(stops)}",
                "not_commands_gave_action": (
                    f"{sum(r['result'] != 'right' for r in oov)}/{len(oov)}"
                ),
            }
        out[split] = by_snr
    return out


def noise_only(
    noises: dict[str, np.ndarray], detector: str | None, **endpoint: object
) -> dict[str, object]:
    """Noise alone in 4 s pieces, digital silence, out-of-vocabulary speech (clean, noisy).

    The noise is played 10 dB below the clips' speech level, as in the 10 dB condition.
    """
    from drivers.audio_in import read_recording

    piece = 4 * 16000
    acted: list[str] = []
    pieces = 0
    cpu_s = 0.0
    for name, noise in noises.items():
        decode = Decoder(detector, **endpoint)
        for start in range(0, len(noise) - piece + 1, piece):
            x = noise[start : start + piece] * (
                LEVEL_RMS / 3 / max(1.0, np.sqrt(np.mean(noise**2)))
            )
            heard = decode(x)
            pieces += 1
            if heard:
                acted.append(f"{name}@{start / 16000:.0f}s: {[h.text for h in heard]}")
        cpu_s += decode.cpu_s
    decode = Decoder(detector, **endpoint)
    silence = decode(np.zeros(10 * 16000))
    jfk = read_recording(SPEECH / "long" / "jfk.wav").astype(np.float64)
    jfk_acted = {}
    for cond, snr in [("clean", None), *[(f"{n}@10dB", 10) for n in noises]]:
        x = jfk if snr is None else mix(jfk, noises[cond.split("@")[0]], snr, 0)
        heard = Decoder(detector, **endpoint)(x)
        jfk_acted[cond] = [h.text for h in heard]
    return {
        "noise_pieces": pieces,
        "noise_pieces_with_action": len(acted),
        "noise_actions": acted,
        # detector and decoder CPU per second of noise heard (always listening), % of one core
        "listening_cpu_pct": round(100 * cpu_s / (pieces * piece / 16000), 1),
        "digital_silence_10s_actions": [h.text for h in silence],
        "jfk_11s_actions": jfk_acted,
    }


def streams(
    clips: list[Clip], noises: dict[str, np.ndarray], detector: str | None, **endpoint: object
) -> dict[str, object]:
    """Held-apart clips in one stream per noise and SNR, noise running between them."""
    held = [c for c in clips if c.speaker in HELD_APART and c.word not in ANSWER_WORDS]
    rng = np.random.default_rng(3)
    out: dict[str, object] = {}
    for snr in SNRS_DB:
        total = {"right": 0, "wrong": 0, "rejected": 0, "actions_in_gaps": 0, "unsafe": 0}
        for noise in noises.values():
            parts, spans, pos = [], [], 0
            for clip in held:
                gap = quiet(rng.uniform(1.5, 2.5), pos)
                parts += [gap, clip.audio]
                pos += len(gap)
                spans.append((pos, pos + len(clip.audio), clip))
                pos += len(clip.audio)
            speech = np.concatenate(parts)
            # the noise level is set against one levelled clip's loud power
            gain = np.sqrt(LEVEL_RMS**2 / 10 ** (snr / 10) / np.mean(noise**2))
            reps = int(np.ceil(len(speech) / len(noise)))
            x = speech + gain * np.tile(noise, reps)[: len(speech)]
            heard = Decoder(detector, **endpoint)(x)
            used = set()
            for a, b, clip in spans:
                mine = [
                    h for h in heard if a / 16000 - 0.1 <= h.end_s and h.start_s <= b / 16000 + 0.1
                ]
                used.update(id(h) for h in mine)
                total[judge(clip, mine)] += 1
                keys = [key(h.action) for h in mine]
                total["unsafe"] += any(k in RAISES for k in keys) and clip.expected not in keys
            total["actions_in_gaps"] += sum(id(h) not in used for h in heard)
        total["of"] = len(held) * len(noises)
        out[str(snr)] = total
    return out


def main(argv: list[str] | None = None) -> dict[str, object]:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.voice_rooms")
    parser.add_argument("--detector", default=None, help="silero, webrtc or pocketsphinx")
    parser.add_argument("--quick", action="store_true", help="single clips only")
    parser.add_argument("--out", help="also write the per-clip rows (JSON) here")
    parser.add_argument("--start-margin-db", type=float, default=None)
    parser.add_argument("--end-margin-db", type=float, default=None)
    args = parser.parse_args(argv)
    endpoint: dict[str, object] = {}
    if args.start_margin_db is not None:
        endpoint["start_margin_db"] = args.start_margin_db
    if args.end_margin_db is not None:
        endpoint["end_margin_db"] = args.end_margin_db
    clips, noises = load_clips(), load_noises()
    wall = time.monotonic()
    rows, cpu_s = single_clips(clips, noises, args.detector, **endpoint)
    audio_s = sum(len(c.audio) for c in clips) / 16000 * (1 + len(noises) * len(SNRS_DB))
    result: dict[str, object] = {
        "detector": args.detector or "default",
        "endpoint": endpoint,
        "speakers": {"tune": TUNE, "held_apart": HELD_APART},
        "clips": len(clips),
        "summary": summary(rows),
        "by_speaker_held_clean": _tally(
            [r for r in rows if r["split"] == "held" and r["snr"] == "clean"], "speaker"
        ),
        "by_word_held_10dB": _tally(
            [r for r in rows if r["split"] == "held" and r["snr"] == 10], "word"
        ),
        "by_noise_held_10dB": _tally(
            [r for r in rows if r["split"] == "held" and r["snr"] == 10], "noise"
        ),
        # endpointing and decoding together, per second of audio heard (not real time)
        "cpu_per_audio_s_pct": round(100 * cpu_s / audio_s, 1),
        "wrong_held": [
            f"{r['snr']} {r['noise']} {r['word']}/{r['file']}: {r['heard']}"
            for r in rows
            if r["split"] == "held" and r["result"] == "wrong"
        ],
    }
    if not args.quick:
        result["noise_only"] = noise_only(noises, args.detector, **endpoint)
        result["streams_held"] = streams(clips, noises, args.detector, **endpoint)
    result["wall_s"] = round(time.monotonic() - wall, 1)
    if args.out:
        Path(args.out).write_text(json.dumps(rows, indent=1))
    return result


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
