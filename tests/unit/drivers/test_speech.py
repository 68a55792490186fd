"""Speech as the listener would get it: real espeak-ng audio, its length, interruption, earcons."""

from __future__ import annotations

import io
import json
import subprocess
import sys
import textwrap
import time
import types
from pathlib import Path

import numpy as np
import pytest

from app.braille import BrailleTranslator
from app.presenter import Presenter, PresenterSettings
from drivers.audio_out import AudioClip, AudioPlayer, NullPlayer
from drivers.braille_out.base import RecordingBraille
from drivers.speech.base import EspeakSpeech, NullSpeech, RecordingSpeech, open_speech
from drivers.speech.earcons import EARCONS, UnknownEarcon, earcon

ROOT = Path(__file__).resolve().parents[3]
SENTENCE = "the quick brown fox jumps over the lazy dog near the river bank"

needs_espeak = pytest.mark.skipif(not EspeakSpeech.check(), reason="espeak-ng is not installed")


class SpyPlayer(NullPlayer):
    """A null sink that notes when playback was stopped."""

    def __init__(self) -> None:
        super().__init__()
        self.stops: list[float] = []

    def stop(self) -> None:
        self.stops.append(time.monotonic())
        super().stop()


@needs_espeak
def test_speech_at_200_wpm_is_measurably_shorter_than_at_120() -> None:
    speech = EspeakSpeech(rate_wpm=120, player=NullPlayer())
    try:
        slow = speech.speak(SENTENCE).duration_s
        speech.configure(rate_wpm=200)
        fast = speech.speak(SENTENCE).duration_s
        speech.configure(rate_wpm=120)
        slow_again = speech.speak(SENTENCE).duration_s  # the new rate holds at once, each way
    finally:
        speech.close()
    assert fast < slow * 0.75
    assert slow_again == pytest.approx(slow, rel=0.05)


@needs_espeak
def test_presenter_audio_at_200_wpm_takes_less_audio_than_at_120() -> None:
    def audio_s(rate_wpm: int) -> float:
        player = NullPlayer()
        speech = EspeakSpeech(player=player)
        presenter = Presenter(
            RecordingBraille(),
            speech,
            BrailleTranslator(),
            PresenterSettings(mode="audio", speech_rate_wpm=rate_wpm),
        )
        with presenter:
            presenter.load_text("reading is a joy")
            assert presenter.wait_until_idle(30)
        speech.close()
        earcon_len = {len(earcon(n, volume=0.6).samples) for n in EARCONS}
        words = [c for c in player.played if len(c.samples) not in earcon_len]
        assert len(words) == 4
        return sum(c.duration_s for c in words)

    assert audio_s(200) < audio_s(120) * 0.8


@needs_espeak
def test_volume_and_voice_settings_reach_the_audio() -> None:
    player = NullPlayer()
    speech = EspeakSpeech(player=player, volume=0.2)
    try:
        speech.speak("hello")
        quiet = np.abs(player.played[-1].samples).max()
        speech.configure(volume=1.0)
        speech.speak("hello")
        loud = np.abs(player.played[-1].samples).max()
        speech.configure(voice="gmw/en-us")
        assert speech.speak("hello").duration_s > 0.2
    finally:
        speech.close()
    assert loud > 2 * quiet
    with pytest.raises(ValueError):
        speech.configure(rate_wpm=0)
    speech.configure(rate_wpm=600)  # beyond espeak-ng's range: the fastest it renders
    assert speech.rate_wpm == 450


@needs_espeak
def test_a_new_word_stops_the_old_one_before_rendering() -> None:
    player = SpyPlayer()
    speech = EspeakSpeech(player=player)
    try:
        speech.speak(SENTENCE)
        assert not player.wait(0.05)  # still playing
        t0 = time.monotonic()
        speech.speak("stop")
        assert player.stops[-1] - t0 < 0.05
        t1 = time.monotonic()
        speech.stop()
        assert player.wait(0.05) and time.monotonic() - t1 < 0.05
    finally:
        speech.close()


@needs_espeak
def test_a_word_superseded_while_rendering_is_not_played() -> None:
    player = NullPlayer()
    speech = EspeakSpeech(player=player)
    original = speech.synth.render

    def slow_render(text: str) -> AudioClip:
        clip = original(text)
        speech.stop()  # "stop" arrives while this word is still being rendered
        return clip

    speech.synth.render = slow_render  # type: ignore[method-assign]
    try:
        utterance = speech.speak("late")
    finally:
        speech.close()
    assert not utterance.played and player.played == []


def test_earcons_are_short_distinct_click_free_tones() -> None:
    clips = {name: earcon(name) for name in EARCONS}
    assert {"line_end", "next_line", "tracking_lost"} <= set(clips)
    for clip in clips.values():
        assert 0.05 < clip.duration_s <= 0.2
        assert abs(int(clip.samples[0])) < 200 and abs(int(clip.samples[-1])) < 200
        assert np.abs(clip.samples).max() > 10000

    def pitch(samples: np.ndarray) -> float:
        spectrum = np.abs(np.fft.rfft(samples.astype(float)))
        return float(np.argmax(spectrum) * 22050 / len(samples))

    line_end = clips["line_end"].samples
    half = len(line_end) // 2
    assert pitch(line_end[:half]) > pitch(line_end[half:])  # falling
    nxt = clips["next_line"].samples
    assert pitch(nxt[: len(nxt) // 2]) < pitch(nxt[len(nxt) // 2 :])  # rising
    assert pitch(clips["tracking_lost"].samples) < 300  # low
    with pytest.raises(UnknownEarcon):
        earcon("fanfare")


def test_recording_speech_writes_json_lines() -> None:
    stream = io.StringIO()
    speech = RecordingSpeech(stream)
    speech.speak("hello")
    speech.play_earcon("line_end")
    lines = [json.loads(x) for x in stream.getvalue().splitlines()]
    assert lines[0]["text"] == "hello" and lines[1]["earcon"] == "line_end"
    assert speech.texts == ["hello"] and speech.earcons[0][1] == "line_end"


def test_null_speech_is_always_there() -> None:
    assert isinstance(open_speech("none"), NullSpeech)
    assert NullSpeech.check()


ASOUNDRC = "pcm.!default { type null }\nctl.!default { type hw card 0 }\n"

PLAYBACK_SCRIPT = textwrap.dedent(
    """
    import json, sys, time
    from drivers.speech.base import open_speech
    notices = []
    speech = open_speech("espeak", notice=notices.append)
    out = {"player": speech.player.name}
    if speech.player.name == "sounddevice":
        player = speech.player
        stops = []
        real_stop = player.stop
        def spy():
            stops.append(time.monotonic())
            real_stop()
        player.stop = spy
        speech.speak(sys.argv[1])
        time.sleep(0.1)
        out["first_audio"] = player.first_audio_t_s is not None
        t0 = time.monotonic()
        speech.speak("next")  # a new word: the old one is cut before "next" is rendered
        out["interrupt_ms"] = (stops[-1] - t0) * 1000
        t1 = time.monotonic()
        speech.stop()
        out["stopped"] = speech.wait(0.05)
        out["stop_ms"] = (time.monotonic() - t1) * 1000
    again = open_speech("espeak", notice=notices.append)
    out["notices"] = notices
    speech.close()
    again.close()
    print(json.dumps(out))
    """
)


def _run_playback(home: Path) -> dict[str, object]:
    env = {"HOME": str(home), "PATH": "/usr/bin:/bin", "OMP_THREAD_LIMIT": "1"}
    proc = subprocess.run(
        [sys.executable, "-c", PLAYBACK_SCRIPT, SENTENCE * 3],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=env,
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    assert "ALSA" not in proc.stdout  # nothing leaks to the terminal
    result: dict[str, object] = json.loads(proc.stdout.strip().splitlines()[-1])
    return result


@needs_espeak
def test_real_sounddevice_playback_is_interrupted_within_50_ms(tmp_path: Path) -> None:
    # PortAudio on an ALSA null PCM under a private HOME: the real SounddevicePlayer path.
    # The null PCM swallows audio faster than real time, so this proves the stream opens, plays
    # and is cut promptly; that a playing word is still playing when cut is asserted above on
    # the real-time null sink.
    (tmp_path / ".asoundrc").write_text(ASOUNDRC)
    result = _run_playback(tmp_path)
    if result["player"] != "sounddevice":
        pytest.skip("PortAudio found no ALSA null device on this machine")
    assert result["first_audio"] is True
    assert result["stopped"] is True
    assert float(result["interrupt_ms"]) < 50
    assert float(result["stop_ms"]) < 50
    assert result["notices"] == []


@needs_espeak
def test_no_sound_card_gives_one_clear_notice(tmp_path: Path) -> None:
    (tmp_path / ".asoundrc").write_text("pcm.!default { type hw card 99 }\n")
    result = _run_playback(tmp_path)
    if result["player"] != "null":
        pytest.skip("this machine has a real sound card")
    assert result["notices"] == ["No sound device found: speech and earcons go to a silent sink."]


def test_speech_dispatcher_backend_with_a_fake_client(monkeypatch: pytest.MonkeyPatch) -> None:
    from drivers.speech import speechd as backend

    calls: list[tuple[str, object]] = []

    class FakeClient:
        def __init__(self, name: str) -> None:
            calls.append(("open", name))

        def set_rate(self, v: int) -> None:
            calls.append(("rate", v))

        def set_volume(self, v: int) -> None:
            calls.append(("volume", v))

        def set_synthesis_voice(self, v: str) -> None:
            calls.append(("voice", v))

        def speak(self, text: str, callback: object = None, event_types: object = None) -> None:
            calls.append(("speak", text))
            assert callable(callback)
            callback("end")  # type: ignore[operator]

        def cancel(self) -> None:
            calls.append(("cancel", None))

        def close(self) -> None:
            calls.append(("close", None))

    fake = types.ModuleType("speechd")
    fake.SSIPClient = FakeClient  # type: ignore[attr-defined]
    fake.CallbackType = types.SimpleNamespace(END="end", CANCEL="cancel")  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "speechd", fake)
    speech = backend.SpeechDispatcherSpeech(rate_wpm=265, volume=0.5, voice="en")
    u = speech.speak("hello there")
    assert speech.wait(1.0)
    speech.close()
    assert ("rate", 0) in calls and ("volume", 0) in calls and ("voice", "en") in calls
    assert ("speak", "hello there") in calls and calls[-1] == ("close", None)
    assert calls.count(("cancel", None)) >= 2  # the new word interrupts; close stops
    assert u.duration_s == pytest.approx(60 * 2 / 265)
    assert backend.ssip_rate(80) == -100 and backend.ssip_rate(450) == 100


def test_speech_dispatcher_check_is_false_without_python3_speechd() -> None:
    import importlib.util

    from drivers.speech.speechd import SpeechDispatcherSpeech

    if importlib.util.find_spec("speechd") is None:
        assert SpeechDispatcherSpeech.check() is False


def test_null_player_keeps_real_time() -> None:
    player: AudioPlayer = NullPlayer()
    player.play(AudioClip(np.zeros(2205, dtype=np.int16), 22050))
    assert not player.wait(0.01)
    assert player.wait(0.5)


@needs_espeak
def test_voices_to_choose_from() -> None:
    speech = EspeakSpeech(player=NullPlayer())
    try:
        voices = speech.voices()
    finally:
        speech.close()
    assert any("en" in v.languages[0] for v in voices if v.languages)


@needs_espeak
def test_two_speech_outputs_keep_their_own_rates() -> None:
    slow = EspeakSpeech(rate_wpm=120, player=NullPlayer())
    fast = EspeakSpeech(rate_wpm=220, player=NullPlayer())
    try:
        first = slow.speak(SENTENCE).duration_s
        fast.speak(SENTENCE)
        again = slow.speak(SENTENCE).duration_s  # espeak-ng's rate is process-wide
    finally:
        slow.close()
        fast.close()
    assert again == pytest.approx(first, rel=0.05)


@needs_espeak
def test_a_voice_set_by_one_output_does_not_leak_into_another() -> None:
    plain = EspeakSpeech(player=NullPlayer())
    other = EspeakSpeech(player=NullPlayer(), voice="roa/fr")
    try:
        before = plain.speak(SENTENCE).duration_s
        other.speak(SENTENCE)
        after = plain.speak(SENTENCE).duration_s
    finally:
        plain.close()
        other.close()
    assert after == pytest.approx(before, rel=0.02)
