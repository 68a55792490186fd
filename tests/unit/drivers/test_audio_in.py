from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from drivers.audio_in import (
    SAMPLE_RATE,
    ArraySource,
    NullSource,
    RecordingError,
    open_source,
    quiet_room,
    read_recording,
    resample,
    write_recording,
)


def _tone(rate: int, hz: float, seconds: float = 1.0) -> np.ndarray:
    t = np.arange(int(rate * seconds)) / rate
    return (8000 * np.sin(2 * np.pi * hz * t)).astype(np.int16)


def _peak_hz(x: np.ndarray, rate: int) -> float:
    spectrum = np.abs(np.fft.rfft(x.astype(np.float64)))
    return float(np.fft.rfftfreq(len(x), 1 / rate)[spectrum.argmax()])


def test_resample_keeps_the_pitch_and_the_length() -> None:
    out = resample(_tone(44100, 1000.0), 44100)
    assert abs(len(out) - SAMPLE_RATE) <= 1
    assert abs(_peak_hz(out, SAMPLE_RATE) - 1000.0) < 2


def test_resample_removes_what_16_khz_cannot_hold() -> None:
    # 11 kHz at 48 kHz would alias to 5 kHz under naive decimation; a proper resampler drops it
    out = resample(_tone(48000, 11000.0), 48000)
    assert np.sqrt((out.astype(np.float64) ** 2).mean()) < 60  # from an RMS of about 5,700


def test_array_source_keeps_real_time() -> None:
    src = ArraySource(np.zeros(8000, np.int16), block_s=0.02)
    t0 = time.monotonic()
    got = 0
    while not src.finished:
        block = src.read(1.0)
        got += 0 if block is None else len(block)
    assert got == 8000
    assert 0.45 <= time.monotonic() - t0 < 1.0


def test_array_source_resamples_its_recording() -> None:
    src = ArraySource(_tone(22050, 440.0), sample_rate=22050, realtime=False)
    assert abs(len(src.samples) - SAMPLE_RATE) <= 1


def test_null_source_hears_nothing_and_open_source_always_gives_one() -> None:
    assert NullSource().read(0.01) is None
    assert open_source(prefer_null=True).name == "none"


def test_a_recording_reads_back_at_16_khz_mono_whatever_it_was_written_at(tmp_path: Path) -> None:
    import wave

    tone = _tone(8000, 440.0)
    stereo = tmp_path / "stereo8k.wav"
    with wave.open(str(stereo), "wb") as w:
        w.setnchannels(2)
        w.setsampwidth(2)
        w.setframerate(8000)
        w.writeframes(np.repeat(tone, 2).tobytes())  # the same tone in both channels
    got = read_recording(stereo)
    assert got.dtype == np.int16 and abs(len(got) - 16000) <= 2  # one second at 16 kHz
    mono = tmp_path / "mono.wav"
    write_recording(mono, got)
    assert np.array_equal(read_recording(mono), got)
    assert abs(_peak_hz(got, SAMPLE_RATE) - 440.0) < 2  # still the same tone


def test_a_file_that_is_not_a_16_bit_wav_says_so(tmp_path: Path) -> None:
    bad = tmp_path / "notes.wav"
    bad.write_text("not audio")
    with pytest.raises(RecordingError, match="is not a WAV file"):
        read_recording(bad)
    with pytest.raises(RecordingError, match=r"notes-missing\.wav"):
        read_recording(tmp_path / "notes-missing.wav")


def test_a_quiet_room_is_quiet_noise_never_digital_zeros() -> None:
    room = quiet_room(1.0)
    assert len(room) == 16000 and np.count_nonzero(room) > 15000
    assert 15 < float(np.sqrt(np.mean(room.astype(float) ** 2))) < 25  # about -64 dBFS
