"""pocketsphinx with its bundled en-us model and the command grammar; heard text → action.

Rejection: the grammar lets an utterance be one command phrase *or* one garbage word. The n-best
list then says how well the best command explains the audio compared with the best garbage word.
A command is accepted when it scores no worse than the best garbage word by more than
``rejection_margin`` (natural log of pocketsphinx's path score). Speech outside the vocabulary
matches a garbage word better than any command and is dropped; so is noise.

The costs of mistakes are not symmetric, and the decision says so:

- a command that resumes reading or raises the stimulation must *beat* the best garbage word
  (``raise_margin``): a miss only means saying it again, a false one can hurt;
- when an emergency-stop phrase scores nearly as well as the best command (``stop_preference``),
  the utterance is heard as "stop": a false stop is harmless, a missed one is not. On the shared
  recordings "stop" and "go" were within 0.01 of each other on the misheard files.

Answers ("yes", "no", "cancel") are in the search only while the app waits for one
(``decode(..., answers=True)``): while reading they mean nothing, and in the grammar they only
competed with real commands (a real "left" was heard as "yes"; docs/voice.md).

A fresh decoder's first utterance: the model's front end removes stationary noise
(``-remove_noise yes`` in its feat.params) with noise statistics that persist from one utterance
to the next and, in a new decoder, start from the utterance's first frame. (The cepstral mean is
*batch*, computed from each utterance alone, so it carries nothing over; measured: with noise
removal off, decoding the same audio twice gives exactly the same scores, with it on it does
not.) A first utterance is therefore decoded twice: once so that the noise statistics follow
its audio, then for real; later ones go on from the statistics the previous ones left. Priming
every utterance was measured too: no more accurate, and it doubled the decoding time. The
adaptation pass searches a one-word grammar: the same front end afterwards, ~9 ms instead of ~32.
The dither is the same for every utterance, so a decision does not change from run to run.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import re
import tempfile
import threading
from collections.abc import Iterable
from dataclasses import dataclass, replace

import numpy as np

from app.voice import grammar
from app.voice.commands import (
    EmergencyStop,
    IntensityStep,
    Resume,
    VoiceAction,
    action_for,
)
from app.voice.endpoint import (
    Endpointer,
    Event,
    SpeechEnded,
)
from app.voice.vad import SpeechPeak

log = logging.getLogger(__name__)

# Measured on the shared recordings and espeak-ng phrases (docs/voice.md): in-vocabulary
# utterances scored at most 0.12 below garbage, out-of-vocabulary ones mostly 0.4 and more.
REJECTION_MARGIN = 0.15
# Resuming and raising need the command to score at least 0.05 better than garbage. Measured
# (docs/voice.md): of 24 out-of-vocabulary espeak-ng phrases, those taken for resume/stronger
# went 3 → 0 (30 held-out ones: 1 → 1); a real "front" the live listener heard as "stronger"
# (0.041 better than garbage) is dropped. Cost: "up", "go on" and "go ahead" from espeak-ng's
# default voice are now missed; none of the 40 real recordings.
RAISE_MARGIN = -0.05
# "stop" within this much of the best command wins (the misheard "stop" files: 0.006 and 0.014;
# 0.1 chosen on the tuning speakers in noise, benchmarks.voice_rooms: stop acted on 4 → 5 of 25
# at 10 dB, 10 → 12 at 20 dB, at the cost of one more false stop in clean speech).
STOP_PREFERENCE = 0.03
# The values below were chosen on the tuning speakers only (benchmarks.voice_rooms, TUNE), clean
# and in five real noises at 20/10/5 dB, and reported on the others (docs/voice.md).
# "stop" is accepted further behind garbage than the rest: a false stop is harmless
STOP_MARGIN = 0.30
# a resume or raise is dropped when a stop phrase scores within this much of it ("never go
# when stop is close behind")
STOP_BEHIND = 0.10
# the heard action must lead the best *different* action in the n-best by this much. Resuming
# and raising: 0.05 (with the lone-hypothesis rule, the tuning speakers' unsafe wrong actions in
# noise went 3/1/0 → 0/1/0 at 20/10/5 dB). Others: 0.01 cut wrong actions at 20 dB 58 → 46 but
# lost 4 of the 40 one-speaker recordings ("left" against "back"), so 0.
RUNNER_UP = 0.0
RAISE_RUNNER_UP = 0.05
NBEST = 40
# An accepted command (but "stop") must also sound like speech: Silero's highest window
# probability over the utterance at least this (app/voice/vad.py, SpeechPeak). Measured
# (docs/voice.md): 60 s of real music gave 11 accepted "commands" ("two", "eight", "up"),
# peaking at 0.59 at most; the one-speaker set's accepted commands clean and in five real
# noises at 20/10/5 dB: no right one under 0.7, 18 wrong ones.
SPEECH_GATE = 0.7
PRIMING_GRAMMAR = "#JSGF V1.0;\ngrammar prime;\npublic <word> = stop;\n"
MAX_HMMS_PER_FRAME = 600
# the two searches: the reading one, and the one while a yes/no question waits
READING_SEARCH = "commands"
ANSWER_SEARCH = "answers"
# Real microphones never deliver exact zeros; digital silence (synthesised speech, a muted
# channel) drives the log filter-bank to its floor and confuses the acoustic model.
DITHER_RMS = 30.0


class VoiceError(Exception):
    """The recogniser could not start (pocketsphinx or its model missing)."""


@dataclass(frozen=True)
class Heard:
    """One recognised command: what was heard, what it means, and when (stream seconds)."""

    text: str
    action: VoiceAction
    start_s: float
    end_s: float
    margin: float  # best garbage minus command score; lower is surer

    def as_json(self) -> dict[str, object]:
        return {
            "text": self.text,
            "command": self.action.action,
            "args": self.action.args(),
            "start_s": round(self.start_s, 3),
            "end_s": round(self.end_s, 3),
        }


@dataclass(frozen=True)
class Decision:
    text: str | None  # the best command phrase, if any
    action: VoiceAction | None  # set when accepted
    margin: float
    best_garbage: str | None
    # how far the best *other* action (and the best stop phrase) scored behind the heard command
    runner_up_gap: float = math.inf
    stop_gap: float = math.inf
    # the best phrase of each action in the n-best with its score, best first (for the
    # reader's templates, app/voice/templates.py, to choose among)
    candidates: tuple[tuple[str, float], ...] = ()
    # Silero's peak speech probability, when the speech gate judged it (None: not asked)
    speech_peak: float | None = None


class CommandRecognizer:
    """A pocketsphinx decoder over the command grammar, fed one utterance at a time."""

    def __init__(
        self,
        rejection_margin: float = REJECTION_MARGIN,
        nbest: int = NBEST,
        raise_margin: float = RAISE_MARGIN,
        stop_preference: float = STOP_PREFERENCE,
        stop_margin: float = STOP_MARGIN,
        stop_behind: float = STOP_BEHIND,
        runner_up: float = RUNNER_UP,
        raise_runner_up: float = RAISE_RUNNER_UP,
        speech_gate: float | None = SPEECH_GATE,
    ) -> None:
        try:
            from pocketsphinx import Config, Decoder
        except ImportError as exc:
            raise VoiceError("pocketsphinx is not installed") from exc
        self.rejection_margin = rejection_margin
        self.nbest = nbest
        self.raise_margin = raise_margin
        self.stop_preference = stop_preference
        self.stop_margin = stop_margin
        self.stop_behind = stop_behind
        self.runner_up = runner_up
        self.raise_runner_up = raise_runner_up
        self.speech_gate = speech_gate
        self._peak: SpeechPeak | None = None
        if speech_gate is not None and SpeechPeak.check():
            self._peak = SpeechPeak()
        self._lock = threading.Lock()
        fd, dict_path = tempfile.mkstemp(prefix="fingereye-", suffix=".dict")
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(grammar.dictionary())
            config = Config(
                hmm=str(grammar.acoustic_model_path()),
                dict=dict_path,
                loglevel="FATAL",
                # a cap on active HMMs per frame bounds the decoding time (a Raspberry Pi has
                # little to spare, and the decode after the pause is part of the latency);
                # measured: 2,000 kept the accuracy, 74 → 48 ms each; 1,000, 62 → 45 ms; 600
                # keeps the 40 recordings, 45 → 40 ms CPU here (docs/voice.md)
                maxhmmpf=MAX_HMMS_PER_FRAME,
            )
            self._decoder = Decoder(config)
        except (RuntimeError, ValueError, OSError) as exc:
            raise VoiceError(f"pocketsphinx could not start: {exc}") from exc
        finally:
            with contextlib.suppress(OSError):
                os.remove(dict_path)
        self._decoder.add_jsgf_string(READING_SEARCH, grammar.jsgf(answers=False))
        self._decoder.add_jsgf_string(ANSWER_SEARCH, grammar.jsgf(answers=True))
        # a one-word grammar for the adaptation pass: the same front end, so the same noise
        # statistics afterwards (checked), at a quarter of the search time (9 against 32 ms)
        self._decoder.add_jsgf_string("prime", PRIMING_GRAMMAR)
        self._decoder.activate_search(READING_SEARCH)
        self._noise_adapted = False  # the noise statistics have followed a first utterance

    def decode(self, samples: np.ndarray, answers: bool = False) -> Decision:
        """Decide on one whole utterance of 16 kHz int16 audio.

        ``answers``: a yes/no question waits, so "yes", "no" and "cancel" are listened for too.
        The utterance is decoded at once rather than streamed while it is spoken: the model's
        cepstral mean is per utterance (batch), and streaming (a running mean) measured worse:
        half of the recordings with the model's initial mean, 37-39 of 40 with one measured on
        them. The listener hides most of the decoding time by starting it at the first pause.
        """
        if not len(samples):
            return Decision(None, None, math.inf, None)
        data = self._dithered(samples)
        raw = data.tobytes()
        with self._lock:
            if not self._noise_adapted:
                # the first utterance: let the noise statistics follow it before deciding on it
                self._decoder.activate_search("prime")
                self._decoder.start_utt()
                self._decoder.process_raw(raw, False, True)
                self._decoder.end_utt()
                self._noise_adapted = True
            self._decoder.activate_search(ANSWER_SEARCH if answers else READING_SEARCH)
            self._decoder.start_utt()
            self._decoder.process_raw(raw, False, True)
            self._decoder.end_utt()
            decision = self._decide()
        return self._gated(decision, samples)

    def _gated(self, decision: Decision, samples: np.ndarray) -> Decision:
        """An accepted command that does not sound like speech (music, a TV's jingle) is not
        one; "stop" is exempt (a false stop is harmless)."""
        gate = self.speech_gate
        if (
            gate is None
            or self._peak is None
            or decision.action is None
            or isinstance(decision.action, EmergencyStop)
        ):
            return decision
        peak = self._peak.peak(samples, enough=gate)
        if peak >= gate:
            return replace(decision, speech_peak=peak)
        return replace(decision, action=None, speech_peak=peak)

    @staticmethod
    def _dithered(samples: np.ndarray) -> np.ndarray:
        # the same dither every time: with a random one, near-ties flipped between runs
        rng = np.random.default_rng(0)
        noisy = samples.astype(np.float32) + rng.normal(0, DITHER_RMS, len(samples))
        return np.clip(noisy, -32768, 32767).astype(np.int16)

    def _scored_a_real_path(self) -> bool:
        """Whether the best path carries acoustic evidence (a log score below zero).

        When pruning leaves no scored path, pocketsphinx returns a degenerate one: score exactly
        zero, every segment too, and an n-best list of that one word. Measured: the second half
        of "go forward" came out that way as a "confident" "ten". No evidence, no command.
        """
        hyp = self._decoder.hyp()
        return hyp is not None and 0.0 < hyp.best_score < 1.0

    def _decide(self) -> Decision:
        best_command: tuple[float, str] | None = None
        best_stop: tuple[float, str] | None = None
        best_garbage: tuple[float, str] | None = None
        per_action: dict[VoiceAction, float] = {}
        phrase_of: dict[VoiceAction, str] = {}
        if not self._scored_a_real_path():
            return Decision(None, None, math.inf, None)
        for i, hyp in enumerate(self._decoder.nbest()):
            if i >= self.nbest or hyp is None:
                break
            text = re.sub(r"\(\d+\)", "", hyp.hypstr).strip()
            if not text or hyp.best_score <= 0:
                continue
            score = math.log(hyp.best_score)
            action = action_for(text)
            if action is not None:
                if score > per_action.get(action, -math.inf):
                    per_action[action] = score
                    phrase_of[action] = text
                if best_command is None or score > best_command[0]:
                    best_command = (score, text)
                if isinstance(action, EmergencyStop) and (
                    best_stop is None or score > best_stop[0]
                ):
                    best_stop = (score, text)
            elif best_garbage is None or score > best_garbage[0]:
                best_garbage = (score, text)
        if best_command is None:
            return Decision(None, None, math.inf, best_garbage[1] if best_garbage else None)
        if best_stop is not None and best_command[0] - best_stop[0] <= self.stop_preference:
            best_command = best_stop  # a near-tie with "stop" is a stop (see the module doc)
        heard = action_for(best_command[1])
        assert heard is not None
        margin = best_garbage[0] - best_command[0] if best_garbage else -math.inf
        others = [score for action, score in per_action.items() if action != heard]
        runner_up_gap = best_command[0] - max(others) if others else math.inf
        stop_gap = best_command[0] - best_stop[0] if best_stop else math.inf
        action = heard if self._accepts(heard, margin, runner_up_gap, stop_gap) else None
        log.debug("heard %r margin %.3f vs %r", best_command[1], margin, best_garbage)
        ranked = sorted(per_action.items(), key=lambda kv: -kv[1])
        return Decision(
            best_command[1],
            action,
            margin,
            best_garbage[1] if best_garbage else None,
            runner_up_gap,
            stop_gap,
            tuple((phrase_of[a], round(score, 4)) for a, score in ranked),
        )

    def _accepts(
        self, heard: VoiceAction, margin: float, runner_up_gap: float, stop_gap: float
    ) -> bool:
        """The asymmetric rule: "stop" easiest, resuming and raising hardest."""
        if isinstance(heard, EmergencyStop):
            return margin <= self.stop_margin
        if raises_or_resumes(heard):
            # never "go" or "stronger" with a stop phrase close behind in the n-best
            if stop_gap < self.stop_behind:
                return False
            if margin == -math.inf and runner_up_gap == math.inf:
                # a lone hypothesis: nothing to compare it with, so no confidence at all.
                # Measured on the tuning speakers in noise: 8 of 9 such wrong actions were
                # "up" (a short word matches a noise burst); no right raise was lone.
                return False
            return margin <= self.raise_margin and runner_up_gap >= self.raise_runner_up
        return margin <= self.rejection_margin and runner_up_gap >= self.runner_up


def raises_or_resumes(action: VoiceAction | None) -> bool:
    """Actions whose false acceptance could hurt: resuming reading, one step stronger.

    A spoken level ("five") can also raise the intensity, but it is bounded by the profile's
    ceilings and ramped by the driver, and a stricter margin (0.02, measured) cost 8 of the 40
    real recordings; so levels keep the normal margin.
    """
    return isinstance(action, Resume) or (isinstance(action, IntensityStep) and action.step > 0)


def decode_audio(
    samples: np.ndarray,
    recognizer: CommandRecognizer | None = None,
    endpointer: Endpointer | None = None,
    block: int = 320,
    answers: bool = False,
) -> list[Heard]:
    """Every command in a 16 kHz int16 recording, through the same path as live listening.

    ``answers``: decode as while a yes/no question waits ("yes", "no", "cancel" heard too).
    """
    rec = recognizer or CommandRecognizer()
    ep = endpointer or Endpointer()
    heard: list[Heard] = []
    blocks: Iterable[np.ndarray] = (samples[i : i + block] for i in range(0, len(samples), block))
    for chunk in blocks:
        heard.extend(_handle(ep.push(chunk), rec, answers))
    heard.extend(_handle(ep.flush(), rec, answers))
    return heard


def utterance_audio(event: SpeechEnded) -> np.ndarray:
    """The audio of an ended utterance that is decoded: up to its last pause when it has one."""
    audio = event.utterance.audio()
    return audio if event.paused_samples is None else audio[: event.paused_samples]


def _handle(events: list[Event], rec: CommandRecognizer, answers: bool) -> list[Heard]:
    out = []
    for event in events:
        if not isinstance(event, SpeechEnded):
            continue  # the live listener starts decoding at a pause; a file waits for the end
        utt = event.utterance
        if not utt.samples:
            continue
        # the same audio the live listener decodes: up to the last pause
        decision = rec.decode(utterance_audio(event), answers)
        if decision.action is not None and decision.text is not None:
            out.append(
                Heard(decision.text, decision.action, utt.start_s, utt.end_s, decision.margin)
            )
    return out
