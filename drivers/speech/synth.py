"""pyttsx3 (espeak-ng) as the text-to-speech front end, rendered to audio, never to the terminal.

pyttsx3 2.99's ``say()`` shells out to ``aplay`` (whose ALSA errors land in the terminal), and
``save_to_file`` prints "Audio saved" on stdout; so only ``save_to_file`` is used, into a private
temporary file, with stdout captured.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import os
import tempfile
import threading
import wave
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from drivers.audio_out import AudioClip
from drivers.errors import MissingDriverDependency

_engine_lock = threading.Lock()  # espeak-ng initialises once per process; one user at a time
# espeak-ng's rate, volume and voice are process-wide, shared by every Pyttsx3Synth: remember
# what is in force there, not per instance (guarded by _engine_lock).
_in_force: list[tuple[int, float, str | None] | None] = [None]
_default_voice: list[str | None] = [None]  # espeak-ng's voice at start, for voice=None


@dataclass(frozen=True)
class Voice:
    id: str
    name: str
    languages: tuple[str, ...]


@contextlib.contextmanager
def _quiet_stdout() -> Any:
    with contextlib.redirect_stdout(io.StringIO()):
        yield


class Pyttsx3Synth:
    """Renders text to an :class:`AudioClip` with pyttsx3's espeak-ng driver."""

    name = "pyttsx3-espeak"

    def __init__(self, rate_wpm: int = 175, volume: float = 1.0, voice: str | None = None) -> None:
        try:
            import pyttsx3
        except ImportError as exc:
            raise MissingDriverDependency("pyttsx3 is not installed") from exc
        with _engine_lock, _quiet_stdout():
            try:
                self._engine = pyttsx3.init("espeak")
            except (RuntimeError, OSError) as exc:
                raise MissingDriverDependency(
                    "espeak-ng could not start: install espeak-ng and libespeak-ng1"
                ) from exc
            if _default_voice[0] is None:
                _default_voice[0] = self._engine.getProperty("voice")
        self._tmpdir = tempfile.mkdtemp(prefix="fingereye-tts-")
        self._counter = 0
        self.rate_wpm = rate_wpm
        self.volume = volume
        self.voice = voice

    @classmethod
    def check(cls) -> bool:
        if importlib.util.find_spec("pyttsx3") is None:
            return False
        import ctypes.util

        return (
            ctypes.util.find_library("espeak-ng") is not None
            or Path("/usr/lib/x86_64-linux-gnu/libespeak-ng.so.1").exists()
        )

    def voices(self) -> list[Voice]:
        with _engine_lock, _quiet_stdout():
            found = self._engine.getProperty("voices")
        return [Voice(v.id, v.name, tuple(v.languages or ())) for v in found]

    def render(self, text: str) -> AudioClip:
        """Synthesise text to mono 16-bit audio at espeak-ng's 22,050 Hz."""
        # pyttsx3's espeak driver loses the end-of-message event when the text holds a newline
        # (and then writes the file late, under the next utterance's name): speak one line.
        text = " ".join(text.split())
        if not text:
            return AudioClip(np.zeros(0, dtype=np.int16), 22050)
        with _engine_lock:
            self._counter += 1
            path = os.path.join(self._tmpdir, f"u{self._counter}.wav")
            engine = self._engine
            with _quiet_stdout():
                self._apply_settings()
                engine.save_to_file(text, path)
                engine.runAndWait()
                # runAndWait can return before espeak-ng has finished a long text; wait for it
                # here so the file is complete and is not written later under another name.
                _synchronize()
            if not os.path.exists(path):
                raise MissingDriverDependency(f"espeak-ng produced no audio for {text[:40]!r}")
            try:
                with wave.open(path, "rb") as wav:
                    rate = wav.getframerate()
                    frames = wav.readframes(wav.getnframes())
            finally:
                with contextlib.suppress(OSError):
                    os.remove(path)
        return AudioClip(np.frombuffer(frames, dtype=np.int16).copy(), rate)

    def _apply_settings(self) -> None:
        # pyttsx3 queues setProperty behind the synthesis it starts in runAndWait, so a new rate
        # only took effect one utterance late (measured: 120 wpm rendered at the previous 200).
        # Set espeak-ng's parameters directly, before the text is queued.
        # voice=None means espeak-ng's default, restored if another synth changed it.
        voice = self.voice or _default_voice[0]
        settings = (int(self.rate_wpm), round(float(self.volume), 3), voice)
        if settings == _in_force[0]:
            return
        try:
            from pyttsx3.drivers.espeak import EspeakDriver
        except ImportError:  # another pyttsx3 layout: fall back to its queued properties
            self._engine.setProperty("rate", settings[0])
            self._engine.setProperty("volume", settings[1])
            if voice:
                self._engine.setProperty("voice", voice)
        else:
            EspeakDriver.setProperty("rate", settings[0])
            EspeakDriver.setProperty("volume", settings[1])
            if voice and voice != (_in_force[0] or (0, 0.0, None))[2]:
                try:
                    EspeakDriver.setProperty("voice", voice)
                except ValueError as exc:
                    raise MissingDriverDependency(f"espeak-ng has no voice {voice!r}") from exc
            # espeak-ng queues parameters in its command FIFO; wait until they are in force.
            _synchronize()
        _in_force[0] = settings

    def close(self) -> None:
        with contextlib.suppress(OSError):
            os.rmdir(self._tmpdir)


def _synchronize() -> None:
    try:
        from pyttsx3.drivers import _espeak
    except ImportError:
        return
    sync = getattr(_espeak.dll, "espeak_Synchronize", None)
    if sync is not None:
        sync()


def write_wav(clip: AudioClip, path: str | os.PathLike[str]) -> None:
    with wave.open(str(path), "wb") as wav:
        wav.setnchannels(1)
        wav.setsampwidth(2)
        wav.setframerate(clip.sample_rate)
        wav.writeframes(clip.samples.astype(np.int16).tobytes())
