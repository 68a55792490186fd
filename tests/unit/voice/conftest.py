from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from app.voice.recognizer import CommandRecognizer
from drivers.audio_in import read_recording


@pytest.fixture(scope="session")
def recognizer() -> CommandRecognizer:
    # One decoder for the session, as in the app: its channel normalisation adapts across
    # utterances (a cold decoder is measurably worse on the first one; see docs/voice.md).
    return CommandRecognizer()


@pytest.fixture(scope="session")
def tts_recognizer() -> CommandRecognizer:
    """A second "session" for the synthetic voice: its channel differs from the recordings'."""
    return CommandRecognizer()


def read_wav(path: Path) -> np.ndarray:
    return read_recording(path)


@pytest.fixture(scope="session")
def espeak(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    """Render a phrase with espeak-ng -w, resample to 16 kHz with soxr, pad with silence."""
    if shutil.which("espeak-ng") is None:
        pytest.skip("espeak-ng is not installed")
    folder = tmp_path_factory.mktemp("espeak")

    def render(text: str, pad_s: float = 0.3) -> np.ndarray:
        path = folder / (text.replace(" ", "_") + ".wav")
        subprocess.run(["espeak-ng", "-w", str(path), text], check=True, timeout=30)
        pad = np.zeros(int(16000 * pad_s), np.int16)
        return np.concatenate([pad, read_wav(path), pad])

    return render
