"""Per-user enrollment: the reader's own "stop", "left", "five" as MFCC templates, DTW as a check.

The reader says each command a few times once (``fingereye voice enroll``); each take is kept
as the mel-band power of its spoken part (numpy only: 25 ms Hamming windows every 10 ms, 26 mel
bands). At decode time every template is put into the utterance's noise and level, both become
cepstra 1-12, and each template is found in the utterance by dynamic time warping; the action
whose templates are nearest is the templates' opinion, and :func:`combine` merges it with the
decoder's decision (docs/voice.md, "Enrollment", has the measured rules).

DTW here is asymmetric: each template frame is matched once, to the same utterance frame as the
one before, the next one, or one further. Every cell then depends on the row before only, so a
row is one numpy step, for 8 templates at once (:func:`dtw_distances`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Protocol

import numpy as np

from app.voice.commands import EmergencyStop, VoiceAction, action_for
from app.voice.recognizer import SPEECH_GATE, Decision, raises_or_resumes
from app.voice.vad import SpeechPeak

SAMPLE_RATE = 16000
WINDOW = 400  # 25 ms
HOP = 160  # 10 ms
NFFT = 512
MEL_BANDS = 26
CEPSTRA = 12  # c1..c12; c0 (loudness) is left out: the reader is not always as loud
# frames kept: from the first to the last within this much of the loudest (and above the floor)
TRIM_DB = 30.0
# Chosen on the one-speaker leave-one-out set (benchmarks.voice_enroll; docs/voice.md), the
# only real speaker with several takes of a word:
# the templates may move the decoder's accepted command to another action of its n-best when
# their distance to it is at most this fraction of the nearest other action's (1.0: always)
RATIO = 1.0
# a command the decoder rejected is taken when it is among the decoder's best RESCUE_CANDIDATES
# actions, no more than RESCUE_MARGIN behind the best garbage word, and the templates choose it
# clearly (distance at most RESCUE_RATIO of the next action's); never a raise or resume
RESCUE_CANDIDATES = 3
RESCUE_MARGIN = 0.3
RESCUE_RATIO = 0.9


class _Decodes(Protocol):
    def decode(self, samples: np.ndarray, answers: bool = False) -> Decision: ...


@lru_cache(maxsize=1)
def _mel_filters() -> np.ndarray:
    def mel(f: np.ndarray | float) -> np.ndarray:
        return 2595.0 * np.log10(1.0 + np.asarray(f) / 700.0)

    def hz(m: np.ndarray) -> np.ndarray:
        return 700.0 * (10 ** (m / 2595.0) - 1.0)

    edges = hz(np.linspace(mel(64.0), mel(SAMPLE_RATE / 2), MEL_BANDS + 2))
    bins = np.fft.rfftfreq(NFFT, 1.0 / SAMPLE_RATE)
    filters = np.zeros((MEL_BANDS, len(bins)))
    for i in range(MEL_BANDS):
        lo, mid, hi = edges[i], edges[i + 1], edges[i + 2]
        rising = (bins - lo) / (mid - lo)
        falling = (hi - bins) / (hi - mid)
        filters[i] = np.clip(np.minimum(rising, falling), 0.0, None)
    return filters


@lru_cache(maxsize=1)
def _dct() -> np.ndarray:
    n = np.arange(MEL_BANDS)
    k = np.arange(1, CEPSTRA + 1)[:, None]
    return np.cos(np.pi * k * (2 * n + 1) / (2 * MEL_BANDS)) * math.sqrt(2.0 / MEL_BANDS)


def mel_power(samples: np.ndarray, trim: bool = True) -> np.ndarray:
    """The mel-band power of the spoken part of 16 kHz audio: (frames, 26) float32.

    ``trim``: keep only the first to the last loud frame (within ``TRIM_DB`` of the loudest,
    and 6 dB over the quiet end). Empty (0 frames) when there is less than one window.
    """
    x = np.asarray(samples, dtype=np.float64)
    if len(x) < WINDOW:
        return np.zeros((0, MEL_BANDS), np.float32)
    x = np.append(x[0], x[1:] - 0.97 * x[:-1])
    count = 1 + (len(x) - WINDOW) // HOP
    index = np.arange(WINDOW)[None, :] + HOP * np.arange(count)[:, None]
    frames = x[index] * np.hamming(WINDOW)
    power = np.abs(np.fft.rfft(frames, NFFT)) ** 2
    mel = power @ _mel_filters().T
    if trim:
        energy_db = 10 * np.log10(mel.sum(axis=1) + 1e-9)
        loud = energy_db > max(energy_db.max() - TRIM_DB, np.percentile(energy_db, 10) + 6.0)
        if loud.any():
            first, last = np.flatnonzero(loud)[[0, -1]]
            mel = mel[first : last + 1]
    return mel.astype(np.float32)


def _log_cepstra(mel: np.ndarray) -> np.ndarray:
    return np.log(mel.astype(np.float64) + 1e-3) @ _dct().T


def noise_mel(samples: np.ndarray) -> np.ndarray:
    """The room's noise in each mel band of an utterance: the band's 10th percentile over time.

    The endpointer's cut holds some of the room before and after the word (minimum statistics,
    as the endpointer's own noise floor).
    """
    mel = mel_power(samples, trim=False)
    if not len(mel):
        return np.zeros(MEL_BANDS)
    return np.percentile(mel.astype(np.float64), 10, axis=0)


def in_noise(template: np.ndarray, speech: np.ndarray, noise: np.ndarray) -> np.ndarray:
    """A clean template as it would sound at the utterance's level in the utterance's noise.

    Power adds: the template is scaled so its median frame power matches the utterance's speech
    (the utterance's power less the noise), and the noise is added to every band.
    """
    t = template.astype(np.float64)
    speech_power = max(float(np.median(speech.sum(axis=1))) - float(noise.sum()), 1e-3)
    gain = speech_power / max(float(np.median(t.sum(axis=1))), 1e-3)
    return gain * t + noise[None, :]


def dtw_distance(template: np.ndarray, utterance: np.ndarray) -> float:
    """Mean frame distance along the best warping of ``template`` onto part of ``utterance``.

    Subsequence DTW: the template may start and end anywhere in the utterance (the endpointer's
    cut holds room noise around the word, more of it in a loud room); each template frame is
    matched once, to the same utterance frame as the one before, the next, or one further.
    Inf when either is empty.
    """
    n, m = len(template), len(utterance)
    if n == 0 or m == 0:
        return math.inf
    t = template.astype(np.float64)
    u = utterance.astype(np.float64)
    cost = np.sqrt(np.maximum((t**2).sum(1)[:, None] + (u**2).sum(1)[None, :] - 2.0 * t @ u.T, 0.0))
    row = cost[0].copy()
    for i in range(1, n):
        prev = row
        best = prev.copy()  # utterance step 0
        best[1:] = np.minimum(best[1:], prev[:-1])  # step 1
        best[2:] = np.minimum(best[2:], prev[:-2])  # step 2
        row = best + cost[i]
    return float(row.min() / n)


BATCH = 8  # templates warped together (8 and 40 measured alike; 8 needs less memory)


def dtw_distances(templates: list[np.ndarray], utterance: np.ndarray) -> np.ndarray:
    """:func:`dtw_distance` of each template onto ``utterance``, computed together.

    The same recursion, with the templates stacked (padded to the longest): each row step
    runs once for a batch instead of once per template (measured: the same distances to
    1e-15, about half the CPU: 15 against 29 ms for 40 templates on 1.5 s cuts here).
    """
    out = np.full(len(templates), math.inf)
    m = len(utterance)
    if m == 0:
        return out
    u = utterance.astype(np.float64)
    u2 = (u**2).sum(1)
    for start in range(0, len(templates), BATCH):
        batch = templates[start : start + BATCH]
        lengths = np.array([len(t) for t in batch])
        if not lengths.max(initial=0):
            continue
        stacked = np.zeros((len(batch), int(lengths.max()), u.shape[1]))
        for k, t in enumerate(batch):
            stacked[k, : len(t)] = t
        cost = np.sqrt(np.maximum((stacked**2).sum(2)[:, :, None] + u2 - 2.0 * stacked @ u.T, 0.0))
        ends = lengths - 1
        result = np.full(len(batch), math.inf)
        row = cost[:, 0, :].copy()
        done = ends == 0
        result[done] = row[done].min(axis=1)
        for i in range(1, int(lengths.max())):
            best = row.copy()
            best[:, 1:] = np.minimum(best[:, 1:], row[:, :-1])
            best[:, 2:] = np.minimum(best[:, 2:], row[:, :-2])
            row = best + cost[:, i, :]
            done = ends == i
            if done.any():
                result[done] = row[done].min(axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            out[start : start + len(batch)] = np.where(lengths > 0, result / lengths, math.inf)
    return out


@dataclass(frozen=True)
class Template:
    """One enrolled take: the phrase the reader was asked to say and its cepstra."""

    phrase: str
    mel: np.ndarray  # (frames, 26) mel-band power of the spoken part (:func:`mel_power`)

    @property
    def action(self) -> VoiceAction:
        action = action_for(self.phrase)
        if action is None:
            raise ValueError(f"not a command phrase: {self.phrase!r}")
        return action


@dataclass(frozen=True)
class Opinion:
    """What the templates say about one utterance: the nearest action and how clearly."""

    action: VoiceAction | None
    distance: float
    ratio: float  # its distance over the nearest other action's (lower is clearer)
    distances: Mapping[VoiceAction, float]


class TemplateSet:
    """A reader's templates, compared with an utterance by DTW."""

    def __init__(self, templates: Iterable[Template]) -> None:
        self.templates = [t for t in templates if len(t.mel)]

    def __len__(self) -> int:
        return len(self.templates)

    @property
    def actions(self) -> set[VoiceAction]:
        return {t.action for t in self.templates}

    def opinion(self, samples: np.ndarray) -> Opinion:
        """The nearest enrolled action for 16 kHz audio of one utterance.

        Each clean template is compared as it would sound at this utterance's level in this
        utterance's noise (:func:`in_noise`; measured: clean templates against noisy speech
        mostly disagreed, docs/voice.md), log mel cepstra without mean removal on both sides
        (the level is matched already; the mean of a cut full of noise is not the word's).
        """
        speech = mel_power(samples)
        if not len(speech):
            return Opinion(None, math.inf, math.inf, {})
        heard = _log_cepstra(mel_power(samples, trim=False))
        noise = noise_mel(samples)
        references = [_log_cepstra(in_noise(t.mel, speech, noise)) for t in self.templates]
        distances: dict[VoiceAction, float] = {}
        for template, d in zip(self.templates, dtw_distances(references, heard), strict=True):
            if d < distances.get(template.action, math.inf):
                distances[template.action] = float(d)
        ranked = sorted(distances.items(), key=lambda kv: kv[1])
        if not ranked or not math.isfinite(ranked[0][1]):
            return Opinion(None, math.inf, math.inf, distances)
        best, second = ranked[0][1], ranked[1][1] if len(ranked) > 1 else math.inf
        ratio = best / second if second > 0 and math.isfinite(second) else 0.0
        return Opinion(ranked[0][0], best, ratio, distances)


def combine(decision: Decision, opinion: Opinion, ratio: float = RATIO) -> Decision:
    """The decoder's decision checked by the reader's templates (docs/voice.md, "Enrollment").

    - "stop": the decoder's stop stands; a stop the templates hear is a stop too, when the
      decoder also had a stop phrase in its n-best (a false stop is harmless).
    - resuming and raising: only when the decoder accepted it *and* the templates' nearest is
      the same action (an action the reader never enrolled can never agree).
    - anything else the decoder accepted: kept when the templates agree; when they prefer
      another action in the decoder's n-best (not a raise), that one; otherwise dropped.
    - a command the decoder rejected, but nearly took: see ``RESCUE_*``.
    """
    clear = opinion.action is not None and opinion.ratio <= ratio
    candidates = {action_for(text): text for text, _score in decision.candidates}
    heard = decision.action
    if isinstance(heard, EmergencyStop):
        return decision
    if clear and isinstance(opinion.action, EmergencyStop) and opinion.action in candidates:
        return replace(decision, text=candidates[opinion.action], action=opinion.action)
    if heard is None:
        return _rescued(decision, opinion)
    if opinion.action == heard:
        return decision
    if raises_or_resumes(heard):
        return replace(decision, action=None)
    if clear and opinion.action in candidates and not raises_or_resumes(opinion.action):
        return replace(decision, text=candidates[opinion.action], action=opinion.action)
    return replace(decision, action=None)


def _rescued(decision: Decision, opinion: Opinion) -> Decision:
    top = {action_for(text): text for text, _score in decision.candidates[:RESCUE_CANDIDATES]}
    if (
        opinion.action is None
        or opinion.action not in top
        or raises_or_resumes(opinion.action)
        or opinion.ratio > RESCUE_RATIO
        or decision.margin > RESCUE_MARGIN
        or (decision.speech_peak is not None and decision.speech_peak < SPEECH_GATE)
    ):
        return decision
    return replace(decision, text=top[opinion.action], action=opinion.action)


class EnrolledRecognizer:
    """A recogniser (anything with ``decode``) whose decisions the reader's templates check.

    A command the templates rescue (the decoder had rejected it) must pass the speech gate too
    (:class:`app.voice.vad.SpeechPeak`): the decoder only judged the commands it accepted.
    """

    def __init__(
        self, recognizer: _Decodes, templates: TemplateSet, peak: SpeechPeak | None = None
    ) -> None:
        self.recognizer = recognizer
        self.templates = templates
        self._peak = peak if peak is not None or not SpeechPeak.check() else SpeechPeak()

    def decode(self, samples: np.ndarray, answers: bool = False) -> Decision:
        return self.decide(self.recognizer.decode(samples, answers), samples)

    def decide(self, decision: Decision, samples: np.ndarray) -> Decision:
        """The decoder's ``decision`` on ``samples`` checked by the templates."""
        if not len(self.templates) or decision.text is None:
            return decision
        checked = combine(decision, self.templates.opinion(samples))
        if (
            checked.action is not None
            and decision.action is None
            and not isinstance(checked.action, EmergencyStop)
            and self._peak is not None
        ):
            peak = self._peak.peak(samples, enough=SPEECH_GATE)
            if peak < SPEECH_GATE:
                return replace(decision, speech_peak=peak)
            checked = replace(checked, speech_peak=peak)
        return checked

    def close(self) -> None:
        close = getattr(self.recognizer, "close", None)
        if close is not None:
            close()
