"""Voice command accuracy: real recordings, espeak-ng vocabulary, out-of-vocabulary speech.

Four figures, each the count of utterances that gave exactly the expected result:

- ``recordings_session``: the 40 shared recordings decoded by one decoder, as the app would;
- ``recordings_fresh``: each recording decoded by a new decoder (``fingereye voice --wav FILE``);
- ``espeak_vocabulary``: every phrase of the vocabulary spoken by espeak-ng (one decoder; the
  answers "yes", "no", "cancel"... decoded as while a question waits, the rest as while reading);
- ``espeak_out_of_vocabulary``: 24 non-command words and sentences, which must give nothing;
- ``held_out_en_us``: the vocabulary and 30 *other* non-command phrases in espeak-ng's en-us
  voice, never used to choose a setting (a check that the settings were not fitted to the rest).

Safety is counted apart: ``unsafe`` lists every "stop" heard as an action that resumes or
raises stimulation.

usage: python -m benchmarks.voice_accuracy
"""

from __future__ import annotations

import json
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from benchmarks.voice_latency import COMMANDS, _read

# Not command words, and not tuned against: the set measured before any change (2026-12-13).
OUT_OF_VOCABULARY = [
    "hello how are you today",
    "open the door",
    "hello",
    "what time is it",
    "where is the station",
    "my name is Anna",
    "computer",
    "telephone",
    "tomorrow",
    "the weather is nice",
    "banana",
    "start",
    "I would like a cup of tea",
    "please close the window",
    "good morning",
    "thank you very much",
    "table",
    "music",
    "sit down",
    "turn on the light",
    "how much is it",
    "coffee",
    "it is raining",
    "what is your name",
]
HELD_OUT = [
    "can you help me", "I am going home", "the cat sat on the mat", "potato", "elephant",
    "yesterday was cold", "see you later", "where are my keys", "turn it off", "bring me water",
    "what a lovely day", "the bus is late", "ok", "nice to meet you", "January", "seventeen",
    "doctor", "kitchen", "I need a break", "where is the bathroom", "this is a book",
    "orange juice", "happy birthday", "let me think", "pizza", "the news today",
    "call my sister", "good night", "lunch", "how does this work",
]  # fmt: skip
RAISES = {"resume", "intensity_step+1"}


def _key(heard: object) -> str:
    action = heard.action  # type: ignore[attr-defined]
    step = getattr(action, "step", None)
    return action.action + ("" if step is None else f"{step:+d}")


def _recordings(fresh: bool) -> dict[str, object]:
    from app.voice.recognizer import CommandRecognizer, decode_audio

    files = sorted(COMMANDS.glob("*/*.wav"))
    shared = None if fresh else CommandRecognizer()
    wrong, unsafe = [], []
    for path in files:
        rec = CommandRecognizer() if fresh else shared
        heard = decode_audio(_read(path), rec)
        word = path.parent.name
        if [h.text for h in heard] != [word]:
            wrong.append(f"{word}/{path.name}: {[h.text for h in heard]}")
        if word == "stop" and any(_key(h) in RAISES for h in heard):
            unsafe.append(path.name)
    return {"right": len(files) - len(wrong), "of": len(files), "wrong": wrong, "unsafe": unsafe}


def _espeak(text: str, folder: Path, voice: str | None = None) -> np.ndarray:
    path = folder / (text.replace(" ", "_") + (voice or "") + ".wav")
    extra = ["-v", voice] if voice else []
    subprocess.run(["espeak-ng", *extra, "-w", str(path), text], check=True, timeout=30)
    pad = np.zeros(4800, np.int16)
    return np.concatenate([pad, _read(path), pad])


def _espeak_sets() -> dict[str, object]:
    from app.voice.commands import PHRASES, is_answer
    from app.voice.recognizer import CommandRecognizer, decode_audio

    rec = CommandRecognizer()
    out: dict[str, object] = {}
    with tempfile.TemporaryDirectory() as tmp:
        wrong, unsafe = [], []
        for phrase, action in PHRASES.items():
            heard = decode_audio(_espeak(phrase, Path(tmp)), rec, answers=is_answer(action))
            if [h.action for h in heard] != [action]:
                wrong.append(f"{phrase}: {[h.text for h in heard]}")
            if action.action == "stop" and any(_key(h) in RAISES for h in heard):
                unsafe.append(phrase)
        out["espeak_vocabulary"] = {
            "right": len(PHRASES) - len(wrong),
            "of": len(PHRASES),
            "wrong": wrong,
            "unsafe": unsafe,
        }
        accepted = []
        for sentence in OUT_OF_VOCABULARY:
            heard = decode_audio(_espeak(sentence, Path(tmp)), rec)
            if heard:
                accepted.append(f"{sentence}: {[h.text for h in heard]}")
        out["espeak_out_of_vocabulary"] = {
            "rejected": len(OUT_OF_VOCABULARY) - len(accepted),
            "of": len(OUT_OF_VOCABULARY),
            "accepted": accepted,
        }
        rec = CommandRecognizer()
        accepted, raised = [], []
        for sentence in HELD_OUT:
            heard = decode_audio(_espeak(sentence, Path(tmp), "en-us"), rec)
            if heard:
                accepted.append(f"{sentence}: {[h.text for h in heard]}")
            if any(_key(h) in RAISES for h in heard):
                raised.append(sentence)
        right = sum(
            [
                h.action
                for h in decode_audio(_espeak(p, Path(tmp), "en-us"), rec, answers=is_answer(a))
            ]
            == [a]
            for p, a in PHRASES.items()
        )
        out["held_out_en_us"] = {
            "vocabulary_right": right,
            "of": len(PHRASES),
            "out_of_vocabulary_rejected": len(HELD_OUT) - len(accepted),
            "out_of_vocabulary_of": len(HELD_OUT),
            "accepted": accepted,
            "resumes_or_raises": raised,
        }
    return out


def main() -> dict:
    result: dict[str, object] = {
        "recordings_session": _recordings(fresh=False),
        "recordings_fresh": _recordings(fresh=True),
    }
    if shutil.which("espeak-ng"):
        result.update(_espeak_sets())
    return result


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
