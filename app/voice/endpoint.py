"""Finding utterances in a stream: pocketsphinx's voice activity detector on 10 ms frames.

The end of an utterance is declared after a short run of non-speech frames (the hang-over). It is
the largest part of a command's latency, so it is kept short (100 ms); it must still be longer
than the silent closure inside a word ("sto-p", "ba-ck"), or one word becomes two utterances.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from app.voice.vad import PocketsphinxDetector, SpeechDetector, open_detector

SAMPLE_RATE = 16000
FRAME_S = 0.01
FRAME = int(SAMPLE_RATE * FRAME_S)
# Inside an utterance a frame this close to the noise floor is silence. 10 dB was chosen on one
# quiet room; in real noise at 10 dB SNR it cut words in half (benchmarks.voice_rooms, tuning
# speakers, Silero: right at 10 dB 77 → 100 of 255 with 4 dB).
END_MARGIN_DB = 4.0
START_MARGIN_DB: float | None = None
FLOOR_WINDOW_S = 3.0
FLOOR_PERCENTILE = 10.0


class NoiseFloor:
    """The room's noise level: a low percentile of the frame energies of the last seconds.

    Minimum statistics: speech rarely fills a whole window, so the quiet end of it is the noise,
    whatever a detector said about each frame. Recomputed every 10 frames (cheap).
    """

    def __init__(
        self, window_frames: int, initial_db: float = 30.0, ready_frames: int = 50
    ) -> None:
        self._energies: deque[float] = deque(maxlen=max(10, window_frames))
        self.db = initial_db
        self._count = 0
        self._ready_frames = ready_frames

    @property
    def ready(self) -> bool:
        """Enough heard to trust it (0.5 s): a stream may open with speech, as a file does
        (espeak-ng's "yes" from its first sample: the floor was the word itself)."""
        return self._count >= self._ready_frames

    def push(self, energy_db: float) -> float:
        self._energies.append(energy_db)
        self._count += 1
        if self._count % 10 == 0 or self._count < 10:
            self.db = float(np.percentile(np.fromiter(self._energies, float), FLOOR_PERCENTILE))
        return self.db


@dataclass
class Utterance:
    """One stretch of speech; times in seconds from the start of the stream."""

    start_s: float
    end_s: float = 0.0
    samples: list[np.ndarray] = field(default_factory=list)

    def audio(self) -> np.ndarray:
        return np.concatenate(self.samples) if self.samples else np.zeros(0, np.int16)


@dataclass(frozen=True)
class SpeechStarted:
    utterance: Utterance
    audio: np.ndarray  # the pre-roll and the first speech frames


@dataclass(frozen=True)
class SpeechContinues:
    audio: np.ndarray


@dataclass(frozen=True)
class SpeechPaused:
    """A short silence after speech: the utterance may be over (decoding can start)."""

    utterance: Utterance
    audio: np.ndarray  # the utterance up to and including this frame


@dataclass(frozen=True)
class SpeechEnded:
    utterance: Utterance
    # when the end came from a pause: the length of the utterance at that pause, which is what
    # gets decoded (the hang-over after it is silence); None for a cut or an overlong utterance
    paused_samples: int | None = None


Event = SpeechStarted | SpeechContinues | SpeechPaused | SpeechEnded


class Endpointer:
    """Turns blocks of 16 kHz audio into start/continue/end events of utterances."""

    def __init__(
        self,
        hangover_s: float = 0.10,
        onset_s: float = 0.03,
        preroll_s: float = 0.25,
        min_speech_s: float = 0.08,
        max_utterance_s: float = 4.0,
        vad_mode: int | None = None,
        warmup_s: float = 0.2,
        tail_s: float = 0.04,
        detector: SpeechDetector | str | None = None,
        start_margin_db: float | None = START_MARGIN_DB,
        floor_window_s: float = FLOOR_WINDOW_S,
        end_margin_db: float = END_MARGIN_DB,
    ) -> None:
        if isinstance(detector, SpeechDetector):
            self.detector = detector
        elif detector is None and vad_mode is not None:
            self.detector = PocketsphinxDetector(vad_mode)
        else:
            self.detector = open_detector(detector)
        # an onset must also stand this far above the room's noise floor (None: no such check)
        self.start_margin_db = start_margin_db
        # inside an utterance, a frame less than this above the floor is silence
        self.end_margin_db = end_margin_db
        self._floor = NoiseFloor(round(floor_window_s / FRAME_S))
        self.hangover = max(1, round(hangover_s / FRAME_S))
        self.onset = max(1, round(onset_s / FRAME_S))
        self.preroll: deque[np.ndarray] = deque(maxlen=max(1, round(preroll_s / FRAME_S)))
        self.min_speech = round(min_speech_s / FRAME_S)
        self.max_frames = round(max_utterance_s / FRAME_S)
        # the detector adapts to the room's noise over its first frames; an onset there is
        # the noise itself (measured: a loud rumble from the first sample was heard as "up")
        self.warmup = round(warmup_s / FRAME_S)
        # decoding starts this long into a pause: the acoustic model wants a little silence
        # after the last word, and the rest of the hang-over hides the decoding time
        self.tail = max(1, min(self.hangover, round(tail_s / FRAME_S)))
        self._pending = np.zeros(0, np.int16)
        self._frames_seen = 0
        self._run = 0  # consecutive speech frames before an utterance starts
        self._silence = 0  # consecutive non-speech frames inside one
        self._speech_frames = 0
        self._utterance: Utterance | None = None

    @property
    def floor_db(self) -> float:
        """The room's noise level now (dB of mean square, int16 units)."""
        return self._floor.db

    @property
    def in_speech(self) -> bool:
        return self._utterance is not None

    @property
    def now_s(self) -> float:
        return self._frames_seen * FRAME_S

    def push(self, block: np.ndarray) -> list[Event]:
        data = np.concatenate([self._pending, np.asarray(block, dtype=np.int16)])
        n = len(data) // FRAME
        self._pending = data[n * FRAME :]
        events: list[Event] = []
        for i in range(n):
            events.extend(self._frame(data[i * FRAME : (i + 1) * FRAME]))
        return events

    def flush(self) -> list[Event]:
        """End the stream: a pending utterance ends here."""
        if self._utterance is None:
            return []
        return self._end(self.now_s)

    def cut(self) -> list[Event]:
        """End the current utterance now (push-to-talk released)."""
        return self.flush()

    @property
    def silence_s(self) -> float:
        """How long the current utterance has been silent (0 outside an utterance)."""
        return self._silence * FRAME_S if self._utterance is not None else 0.0

    def end_pause(self) -> list[Event]:
        """End the current utterance at its pause, before the full hang-over has run.

        For a caller that already knows what was said (the listener's decode at the pause is a
        complete command): the utterance ends where the pause began, exactly as it would after
        the hang-over, so the same audio is decoded. Nothing happens outside a pause.
        """
        if self._utterance is None or self._silence < self.tail:
            return []
        paused = sum(len(s) for s in self._utterance.samples) - (self._silence - self.tail) * FRAME
        return self._end(self.now_s - self._silence * FRAME_S, paused)

    def _frame(self, frame: np.ndarray) -> list[Event]:
        speech = self.detector.is_speech(frame)
        self._frames_seen += 1
        energy_db = 10 * float(np.log10(np.mean(frame.astype(np.float64) ** 2) + 1.0))
        # the room's noise level, learnt from every frame (the quiet end of the last seconds),
        # not only from frames the detector already calls silence: in a loud room it calls
        # the noise itself speech, and a floor learnt from silence alone never rises to it
        floor_db = self._floor.push(energy_db)
        if not self._floor.ready:
            pass  # the detector alone decides until the floor has heard half a second
        elif speech and self._utterance is not None and energy_db < floor_db + self.end_margin_db:
            # the detector smooths its decision and calls a fading tail speech for up to
            # ~100 ms (measured); a frame this close to the noise floor is the end of a word
            speech = False
        elif (
            speech
            and self._utterance is None
            and self.start_margin_db is not None
            and energy_db < floor_db + self.start_margin_db
        ):
            speech = False  # a loud room's steady noise, not a word rising above it
        utt = self._utterance
        if utt is None:
            self.preroll.append(frame)
            self._run = self._run + 1 if speech and self._frames_seen > self.warmup else 0
            if self._run < self.onset:
                return []
            start_s = self.now_s - self._run * FRAME_S
            utt = Utterance(start_s)
            audio = np.concatenate(list(self.preroll))
            utt.samples.append(audio)
            self.preroll.clear()
            self._utterance, self._silence, self._speech_frames = utt, 0, self._run
            self._run = 0
            return [SpeechStarted(utt, audio)]
        utt.samples.append(frame)
        events: list[Event] = [SpeechContinues(frame)]
        if speech:
            self._silence = 0
            self._speech_frames += 1
        else:
            self._silence += 1
            if self._silence == self.tail:
                events.append(SpeechPaused(utt, utt.audio()))
        frames = sum(len(s) for s in utt.samples) // FRAME
        if self._silence >= self.hangover:
            paused = sum(len(s) for s in utt.samples) - (self._silence - self.tail) * FRAME
            events.extend(self._end(self.now_s - self._silence * FRAME_S, paused))
        elif frames >= self.max_frames:
            events.extend(self._end(self.now_s))
        return events

    def _end(self, end_s: float, paused_samples: int | None = None) -> list[Event]:
        utt, self._utterance = self._utterance, None
        assert utt is not None
        utt.end_s = end_s
        if self._speech_frames < self.min_speech:
            # a click or a breath: end it so the decoder resets, but nobody will act on it
            utt.samples.clear()
        return [SpeechEnded(utt, paused_samples)]
