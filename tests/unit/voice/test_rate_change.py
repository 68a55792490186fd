"""A sound card that changes its sample rate mid-stream: noticed, said once, reopened, no garbage.

The real :class:`SounddeviceSource` runs on a simulated sounddevice module: a device playing a
scene of real recordings in real time, whose rate goes from 16 to 48 kHz under the open stream
(its frames then come three times as fast: read as 16 kHz they are speech three times slower).
"""

from __future__ import annotations

import threading
import time
from types import SimpleNamespace
from typing import Any

import numpy as np

from app.voice.commands import IntensityLevel, Navigate
from app.voice.listener import VoiceListener
from app.voice.recognizer import CommandRecognizer, Heard
from drivers.audio_in import RateWatch, SounddeviceSource, resample
from drivers.speech.base import RecordingSpeech
from tests.unit.voice.test_listener import FIVE, RIGHT

ROOM = np.random.default_rng(3).normal(0, 30, 16000).astype(np.int16)


class SimulatedCard:
    """The parts of the sounddevice module the source uses, over one simulated input device.

    ``scene`` (16 kHz) plays in real time; from ``switch_s`` on the device runs at ``new_hz``.
    """

    def __init__(self, scene: np.ndarray, switch_s: float, new_hz: int) -> None:
        self.switch_s, self.new_hz = switch_s, new_hz
        self.scene = {16000: scene, new_hz: resample(scene, 16000, new_hz)}
        self.started_at: float | None = None
        self.opened_at_hz: list[int] = []
        self.done = threading.Event()

    def now_s(self) -> float:
        if self.started_at is None:
            self.started_at = time.monotonic()
        return time.monotonic() - self.started_at

    def rate(self) -> int:
        return self.new_hz if self.now_s() >= self.switch_s else 16000

    def query_devices(self, device: object = None, kind: str | None = None) -> dict[str, Any]:
        return {"default_samplerate": float(self.rate())}

    def InputStream(self, **kw: Any) -> _Stream:  # sounddevice's name
        self.opened_at_hz.append(int(kw["samplerate"]))
        return _Stream(self, kw["blocksize"], kw["callback"])


class _Stream:
    def __init__(self, card: SimulatedCard, block: int, callback: Any) -> None:
        self.card, self.block, self.callback = card, block, callback
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def start(self) -> None:
        self._thread.start()

    def _run(self) -> None:
        # like a sound card, on the hardware's clock: block k is due when its frames are in,
        # however late the callback ran before (a busy machine, or a decode holding the
        # interpreter lock, delays it; the hardware never drifts)
        card = self.card
        position_s = card.now_s()
        while not self._stop.is_set():
            rate = card.rate() if position_s < card.switch_s else card.new_hz
            audio = card.scene[rate]
            i = int(position_s * rate)
            if i >= len(audio):
                card.done.set()
                return
            position_s += self.block / rate
            delay = position_s - card.now_s()
            if delay > 0 and self._stop.wait(delay):
                return
            chunk = audio[i : i + self.block]
            chunk = np.pad(chunk, (0, self.block - len(chunk)))
            # the capture time as PortAudio gives it: the hardware's, not the callback's
            times = SimpleNamespace(inputBufferAdcTime=1.0 + position_s)
            self.callback(chunk.reshape(-1, 1), self.block, times, None)

    def stop(self) -> None:
        # as PortAudio's: once stop() returns, no callback of this stream runs any more
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(5)

    def close(self) -> None:
        self.stop()


def test_rate_watch_accepts_the_opened_rate_and_measures_a_changed_one() -> None:
    watch = RateWatch(16000)
    t = 0.0
    for k in range(100):  # 2 s of 20 ms blocks, a little jitter
        t += 0.02 + (0.002 if k % 2 else -0.002)
        assert watch.push(320, t) is None
    for k in range(5):  # a busy machine holds a callback up 150 ms, then the rest catch up
        t += 0.15 if k == 0 else 0.0
        assert watch.push(320, t) is None
    for _ in range(100):
        t += 0.02
        assert watch.push(320, t) is None
    measured = None
    for _ in range(200):  # the device now runs at 48 kHz: 320 frames every 6.7 ms
        t += 320 / 48000
        measured = watch.push(320, t) or measured
    assert measured is not None and abs(measured - 48000) < 2000


def test_a_rate_change_mid_stream_is_said_once_and_listening_goes_on(
    recognizer: CommandRecognizer,
) -> None:
    # the room, "right", the room; the card switches to 48 kHz as "five" begins (that "five"
    # is garbage until the stream is reopened), then the room and "five" again
    scene = np.concatenate([ROOM[:8000], RIGHT, ROOM])
    switch_s = len(scene) / 16000
    scene = np.concatenate([scene, FIVE, ROOM, ROOM, FIVE, ROOM, ROOM])
    card = SimulatedCard(scene, switch_s, 48000)
    source = SounddeviceSource(backend=card)
    got: list[Heard] = []
    speech = RecordingSpeech()
    listener = VoiceListener(
        source, got.append, speech=speech, recognizer=recognizer, always_listening=True
    )
    listener.start()
    assert card.done.wait(60)
    time.sleep(0.5)
    listener.close()
    assert card.opened_at_hz == [16000, 48000]
    assert listener.notices == ["Microphone rate changed.", "Microphone restored."]
    assert speech.texts.count("Microphone rate changed.") == 1
    assert [h.action for h in got] == [Navigate("right"), IntensityLevel(5)]
    # the "five" acted on is the second one, heard after it was played (not the garbage)
    second_five_s = switch_s + len(FIVE) / 16000 + 2.0
    assert card.started_at is not None
    assert listener.delivered_at[1] - card.started_at > second_five_s
