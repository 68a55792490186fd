"""Enrollment measured: the decoder alone against the decoder checked by the reader's templates.

Leave-one-out over every speaker with at least two clips of a word. In ``tests/data/speech``
that is only the one-speaker set ("ros": ten words, four takes each); each of the six other
speakers has one clip per word, so no held-apart speaker can be enrolled on some clips and
tested on others (docs/voice.md says so). For each test clip the templates are every other
clip of the speaker (so three takes of its own word, four of each other word), enrolled clean
as a reader would in a quiet room; the test clip is decoded clean and mixed with each real
noise at 20, 10 and 5 dB SNR (``benchmarks.voice_rooms``' levelling and mixing), one decoder
per condition as in the app. Each utterance is decoded once; the decoder's decision is then
checked by the templates exactly as the app does (``EnrolledRecognizer.decide``).

Also: the same templates listening to things that are not this reader's commands — noise alone
(4 s pieces), ``long/jfk.wav`` (out-of-vocabulary speech), "on"/"off" and other speakers'
clips: enrollment must not add false actions there.

usage: python -m benchmarks.voice_enroll [--quick] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import resource
import time
from collections import defaultdict
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from benchmarks.voice_rooms import (
    ANSWER_WORDS,
    RAISES,
    SNRS_DB,
    SPEECH,
    Clip,
    key,
    load_clips,
    load_noises,
    mix,
    quiet,
    to_int16,
)


def utterances(
    audio: np.ndarray, decode: Callable[[np.ndarray, bool], object], answers: bool = False
) -> list[tuple[object, np.ndarray]]:
    """Every utterance the endpointer finds, with the decoder's decision on it."""
    from app.voice.endpoint import Endpointer, SpeechEnded
    from app.voice.recognizer import utterance_audio

    ep = Endpointer()
    samples = to_int16(audio)
    out = []
    events = []
    for i in range(0, len(samples), 320):
        events.extend(ep.push(samples[i : i + 320]))
    events.extend(ep.flush())
    for event in events:
        if isinstance(event, SpeechEnded) and event.utterance.samples:
            cut = utterance_audio(event)
            out.append((decode(cut, answers), cut))
    return out


def enrolled_features(clip: Clip) -> np.ndarray:
    """The template of one enrollment take: its longest utterance, as the enroll flow keeps."""
    from app.voice.templates import mel_power

    cuts = [cut for _d, cut in utterances(clip.audio, lambda a, b: None)]
    longest = max(cuts, key=len) if cuts else to_int16(clip.audio)
    return mel_power(longest)


def judge(expected: str | None, keys: list[str]) -> str:
    if not keys:
        return "rejected" if expected is not None else "right"
    return "right" if keys == [expected] else "wrong"


def main(argv: list[str] | None = None) -> dict[str, object]:
    from app.voice.recognizer import CommandRecognizer
    from app.voice.templates import EnrolledRecognizer, Template, TemplateSet
    from app.voice.vad import SpeechPeak

    parser = argparse.ArgumentParser(prog="python -m benchmarks.voice_enroll")
    parser.add_argument("--quick", action="store_true", help="clean and 10 dB only")
    parser.add_argument("--out", help="also write the per-clip rows (JSON) here")
    args = parser.parse_args(argv)

    clips = load_clips()
    noises = load_noises()
    counts: dict[str, int] = defaultdict(int)
    for c in clips:
        counts[f"{c.speaker}/{c.word}"] += 1
    enrollable = {k for k, n in counts.items() if n >= 2}
    speakers = sorted({k.split("/")[0] for k in enrollable})
    per_speaker_words = {
        s: sorted(w for (sp, w) in (k.split("/") for k in counts) if sp == s) for s in speakers
    }
    takes = [c for c in clips if f"{c.speaker}/{c.word}" in enrollable]
    templates = {c.name: Template(c.word, enrolled_features(c)) for c in takes}

    snrs = (10,) if args.quick else SNRS_DB
    conditions: list[tuple[str, float | None]] = [("clean", None)]
    conditions += [(n, s) for s in snrs for n in noises]
    rows: list[dict[str, object]] = []
    opinion_cpu: list[float] = []
    peak = SpeechPeak() if SpeechPeak.check() else None
    for noise_name, snr in conditions:
        rec = CommandRecognizer()
        for i, clip in enumerate(takes):
            audio = clip.audio
            if snr is not None:
                audio = mix(audio, noises[noise_name], snr, offset=7919 * i)
            answers = clip.word in ANSWER_WORDS
            own = TemplateSet(
                templates[c.name] for c in takes if c.speaker == clip.speaker and c != clip
            )
            enrolled = EnrolledRecognizer(rec, own, peak)
            heard: dict[str, list[str]] = {"decoder": [], "enrolled": []}
            for decision, cut in utterances(audio, rec.decode, answers):
                if decision.action is not None:  # type: ignore[attr-defined]
                    heard["decoder"].append(key(decision.action))  # type: ignore[attr-defined]
                cpu = time.process_time()
                checked = enrolled.decide(decision, cut)  # type: ignore[arg-type]
                if decision.text is not None:  # type: ignore[attr-defined]
                    opinion_cpu.append(time.process_time() - cpu)
                if checked.action is not None:
                    heard["enrolled"].append(key(checked.action))
            for way, keys in heard.items():
                rows.append(
                    {
                        "way": way,
                        "speaker": clip.speaker,
                        "word": clip.word,
                        "clip": clip.name,
                        "noise": noise_name,
                        "snr": "clean" if snr is None else f"{snr} dB",
                        "heard": keys,
                        "result": judge(clip.expected, keys),
                        "unsafe_wrong": any(k in RAISES for k in keys if k != clip.expected),
                        "stop_as_resume": clip.word == "stop" and any(k in RAISES for k in keys),
                    }
                )

    # not this reader's commands: noise alone, jfk, other speakers and "on"/"off"
    false_actions = not_commands(templates, takes, clips, noises, peak)

    result: dict[str, object] = {
        "benchmark": "voice_enroll",
        "enrollable": {s: per_speaker_words[s] for s in speakers},
        "clips_per_speaker_word": dict(sorted(counts.items())),
        "summary": summary(rows),
        "per_word": per_word(rows),
        "not_commands": false_actions,
        "template_cpu_ms_per_utterance": {
            "median": round(1000 * float(np.median(opinion_cpu)), 2) if opinion_cpu else None,
            "p95": round(1000 * float(np.percentile(opinion_cpu, 95)), 2) if opinion_cpu else None,
            "templates": len(templates) - 1,
        },
        "max_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
        "loadavg": Path("/proc/loadavg").read_text().split()[:3],
        "utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    if args.out:
        Path(args.out).write_text(json.dumps(rows, indent=1))
    print(json.dumps(result, indent=1))
    return result


def not_commands(
    templates: Mapping[str, object],
    takes: list[Clip],
    clips: list[Clip],
    noises: dict[str, np.ndarray],
    peak: object,
) -> dict[str, dict[str, int]]:
    """Pieces with any action, of audio that is no command of the enrolled reader."""
    from app.voice.recognizer import CommandRecognizer
    from app.voice.templates import EnrolledRecognizer, TemplateSet
    from drivers.audio_in import read_recording

    pieces: list[tuple[str, np.ndarray]] = []
    for name, noise in noises.items():
        level = 3000.0 / 10 ** (10 / 20) / max(1e-9, float(np.sqrt(np.mean(noise**2))))
        for j in range(0, len(noise) - 64000, 64000):
            pieces.append((f"noise:{name}", noise[j : j + 64000] * level))
    jfk = read_recording(SPEECH / "long" / "jfk.wav").astype(np.float64)
    pieces.append(("jfk", np.concatenate([quiet(0.5, 1), jfk, quiet(0.5, 2)])))
    names = {c.name for c in takes}
    for c in clips:
        if c.name not in names:
            pieces.append(("other speakers" if c.expected else "on/off", c.audio))
    out: dict[str, dict[str, int]] = defaultdict(lambda: {"pieces": 0, "decoder": 0, "enrolled": 0})
    rec = CommandRecognizer()
    enrolled = EnrolledRecognizer(rec, TemplateSet(templates.values()), peak)  # type: ignore[arg-type]
    for kind, audio in pieces:
        row = out[kind]
        row["pieces"] += 1
        got = {"decoder": 0, "enrolled": 0}
        for decision, cut in utterances(audio, rec.decode):
            got["decoder"] += decision.action is not None  # type: ignore[attr-defined]
            got["enrolled"] += enrolled.decide(decision, cut).action is not None  # type: ignore[arg-type]
        for way, n in got.items():
            row[way] += 1 if n else 0
    return dict(out)


def summary(rows: list[dict[str, object]]) -> dict[str, dict[str, object]]:
    out: dict[str, dict[str, object]] = {}
    for way in sorted({str(r["way"]) for r in rows}):
        for snr in ("clean", *(f"{s} dB" for s in SNRS_DB)):
            sel = [r for r in rows if r["way"] == way and r["snr"] == snr]
            if not sel:
                continue
            n = len(sel)
            stops = [r for r in sel if r["word"] == "stop"]
            out[f"{way} {snr}"] = {
                "n": n,
                "right": sum(r["result"] == "right" for r in sel),
                "wrong": sum(r["result"] == "wrong" for r in sel),
                "rejected": sum(r["result"] == "rejected" for r in sel),
                "unsafe_wrong": sum(bool(r["unsafe_wrong"]) for r in sel),
                "stop_acted_on": f"{sum(r['result'] == 'right' for r in stops)}/{len(stops)}",
                "stop_as_resume": sum(bool(r["stop_as_resume"]) for r in sel),
            }
    return out


def per_word(rows: list[dict[str, object]]) -> dict[str, dict[str, str]]:
    """ "right/wrong/rejected" per word and SNR, decoder alone and enrolled (default ratio)."""
    out: dict[str, dict[str, str]] = defaultdict(dict)
    for way in ("decoder", "enrolled"):
        for r in rows:
            if r["way"] != way:
                continue
            cell = f"{r['speaker']}/{r['word']} {r['snr']}"
            out[cell].setdefault(way, "0/0/0")
            right, wrong, rejected = (int(v) for v in out[cell][way].split("/"))
            right += r["result"] == "right"
            wrong += r["result"] == "wrong"
            rejected += r["result"] == "rejected"
            out[cell][way] = f"{right}/{wrong}/{rejected}"
    return dict(sorted(out.items()))


if __name__ == "__main__":
    main()
