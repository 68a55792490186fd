"""Issue 15 in the Textual pilot: every key answers, notices are never lost, grade and code,
profiles created and deleted in the app, F6's state, the last-message key, goodbye."""

from __future__ import annotations

import asyncio
from pathlib import Path

from app.reading.backend import ReadingMode
from app.reading.presenter_backend import PresenterReadingBackend
from app.reading.profiles import InMemoryProfiles, TuiProfile
from app.reading.speech_log import LoggedSpeech, heard, read_log
from app.tui import keymap
from app.tui.app import FingerEyeApp
from app.tui.screens.profiles import ProfilesScreen
from app.voice.control import NO_MICROPHONE
from drivers.braille_out.base import RecordingBraille
from drivers.cells import to_unicode
from drivers.speech.base import RecordingSpeech
from tests.fakes.tui_fakes import PIN, WORDS, make_rig, run_async, settle, until

SIZE = (100, 40)

#: Keys no binding takes: each still gets an answer.
UNBOUND = ("z", "q", "a", "f10", "f11", "k")


async def _press_and_hear(rig: object, pilot: object, key: str) -> list[str]:
    app = rig.app  # type: ignore[attr-defined]
    before = len(rig.spoken)  # type: ignore[attr-defined]
    await pilot.press(key)  # type: ignore[attr-defined]
    await settle(app, pilot, 0.15)
    return rig.spoken[before:]  # type: ignore[attr-defined,no-any-return]


@run_async
async def test_every_key_of_the_key_map_gets_a_spoken_answer_in_braille_mode() -> None:
    rig = make_rig()
    silent: list[str] = []
    async with rig.app.run_test(size=SIZE) as pilot:
        await settle(rig.app, pilot)
        assert rig.backend.state().mode is ReadingMode.BRAILLE
        keys = [k for key in keymap.BOUND_KEYS if key.id != "quit" for k in key.keys.split(",")]
        controls = ("tab", "down", "up", "left", "right", "space", "enter")
        for key in [*keys, *UNBOUND, "ctrl+c", *controls]:
            answer = await _press_and_hear(rig, pilot, key)
            if not answer:
                silent.append(key)
            if key == "f9":  # self-voicing went off (said so): on again
                await _press_and_hear(rig, pilot, "f9")
            if len(rig.app.screen_stack) > 2:
                await pilot.press("escape")  # F1, F3-F5 opened a screen: back to Reading
                await settle(rig.app, pilot)
        assert silent == []
        assert "Z: no command; F1 lists the keys" in rig.spoken
        assert "F10: no command; F1 lists the keys" in rig.spoken


@run_async
async def test_tab_on_a_screen_with_one_control_says_it_again() -> None:
    rig = make_rig()
    async with rig.app.run_test(size=SIZE) as pilot:
        await settle(rig.app, pilot)
        await pilot.press("f5")  # the PIN screen: the field and the Unlock button
        await settle(rig.app, pilot)
        heard_tab = await _press_and_hear(rig, pilot, "tab")
        assert heard_tab and heard_tab[-1].startswith("Unlock, button")


@run_async
async def test_where_am_i_says_stopped_after_the_emergency_stop_and_f7_repeats() -> None:
    rig = make_rig()
    async with rig.app.run_test(size=SIZE) as pilot:
        await settle(rig.app, pilot)
        await pilot.press("p")
        await settle(rig.app, pilot)
        await pilot.press("ctrl+x")
        await settle(rig.app, pilot)
        await pilot.press("f6")
        await settle(rig.app, pilot)
        where = rig.spoken[-1]
        assert where.startswith("Reading screen. ")
        assert "stopped, stimulation off, P reads again, word " in where
        assert ", line 1" in where
        await pilot.press("f7")
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "last notice: page ready, 4 words"  # the notice, again
        await pilot.press("p")
        await settle(rig.app, pilot)
        await pilot.press("f6")
        await settle(rig.app, pilot)
        assert ". reading, word " in rig.spoken[-1] or ". end of page, " in rig.spoken[-1]


@run_async
async def test_braille_grade_and_code_change_the_cells_at_once_and_are_said() -> None:
    rig = make_rig(profiles=[TuiProfile("Ana", braille_grade=2)])
    async with rig.app.run_test(size=SIZE) as pilot:
        await settle(rig.app, pilot)
        st = rig.backend.state()
        assert (st.braille_grade, st.braille_code) == (2, "ueb")
        grade2 = st.cells  # "This" in grade 2: ⠠⠹ (the "th" contraction)
        await pilot.press("g")
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "braille grade 1 UEB"
        st = rig.backend.state()
        assert st.word == "This" and st.cells != grade2
        assert to_unicode(st.cells) == "⠠⠞⠓⠊⠎"  # grade 1 spells every letter
        shown = str(rig.app.screen.query_one("#braille").render())
        assert shown == "Braille: ⠠⠞⠓⠊⠎"
        await pilot.press("c")
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "braille grade 1 EBAE"
        ebae = rig.backend.state().cells
        await pilot.press("p")
        await until(lambda: len(rig.braille.shown) >= 2, pilot)
        # What reaches the glove is the new grade's cells, not grade 2's.
        given = [tuple(s.cells) for s in rig.braille.shown if s.cells]
        assert tuple(ebae) in given and tuple(grade2) not in given


@run_async
async def test_a_grade_1_profile_turns_the_page_to_grade_1_and_says_so() -> None:
    rig = make_rig(profiles=[TuiProfile("Ana"), TuiProfile("Ben", braille_grade=1)])
    async with rig.app.run_test(size=SIZE) as pilot:
        await settle(rig.app, pilot)
        rig.app.use_profile("Ben")
        await settle(rig.app, pilot)
        assert rig.spoken[-1].endswith("braille grade 1 UEB")
        assert to_unicode(rig.backend.state().cells) == "⠠⠞⠓⠊⠎"


@run_async
async def test_profiles_are_created_switched_and_deleted_on_the_profiles_screen() -> None:
    rig = make_rig(profiles=[TuiProfile("Ana")])
    async with rig.app.run_test(size=SIZE) as pilot:
        await settle(rig.app, pilot)
        await pilot.press("f3")
        await settle(rig.app, pilot)
        assert isinstance(rig.app.screen, ProfilesScreen)
        assert "1 profile on this device" in rig.spoken[-1]  # not "1 profiles"
        rig.app.screen.query_one("#profile-name").focus()
        await settle(rig.app, pilot)
        assert rig.spoken[-1].startswith("New profile name, edit")
        await pilot.press(*"Bob", "tab")
        await settle(rig.app, pilot)
        assert rig.spoken[-1].startswith("Create, button")
        await pilot.press("enter")
        await settle(rig.app, pilot)
        assert rig.spoken[-1].startswith("created profile Bob")
        assert rig.profiles.names() == ["Ana", "Bob"]
        bob = next(b for b in rig.app.screen.query(".profile") if b.name == "Bob")
        bob.focus()
        await settle(rig.app, pilot)
        await pilot.press("space")
        await settle(rig.app, pilot)
        assert rig.spoken[-1].startswith("profile Bob: mode braille")
        # Delete Ana (not in use any more): twice, the first press asks.
        rig.app.screen.query_one("#profile-name").focus()
        await pilot.press(*"Ana")
        rig.app.screen.query_one("#profile-delete").focus()
        await settle(rig.app, pilot)
        await pilot.press("enter")
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "delete Ana? Press Delete again to delete it"
        assert rig.profiles.names() == ["Ana", "Bob"]
        await pilot.press("enter")
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "deleted profile Ana; 1 profile on this device"
        assert rig.profiles.names() == ["Bob"]


@run_async
async def test_a_new_profile_never_starts_above_the_ceilings_in_use_without_the_pin() -> None:
    # Ana's clinician set 3 mA; a new profile would start at the default 6 mA ceiling.
    rig = make_rig(profiles=[TuiProfile("Ana", max_intensity_ma=3.0, intensity_ma=1.0)])
    async with rig.app.run_test(size=SIZE) as pilot:
        await settle(rig.app, pilot)
        await pilot.press("f3")
        await settle(rig.app, pilot)
        screen = rig.app.screen
        screen.query_one("#profile-name").focus()
        await pilot.press(*"Eve")
        screen.query_one("#profile-create").focus()
        await settle(rig.app, pilot)
        await pilot.press("enter")
        await settle(rig.app, pilot)
        assert "needs the clinician PIN" in rig.spoken[-1]
        screen.query_one("#profile-duplicate").focus()
        await settle(rig.app, pilot)
        await pilot.press("enter")
        await settle(rig.app, pilot)
        assert "needs the clinician PIN" in rig.spoken[-1]
        assert rig.profiles.names() == ["Ana"]
        rig.app.clinician_unlocked = True  # what the accepted PIN sets (test_tui: the PIN)
        await pilot.press("enter")
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "duplicated Ana as Eve"
        assert rig.profiles.get("Eve").max_intensity_ma == 3.0


@run_async
async def test_control_q_says_goodbye_before_quitting() -> None:
    rig = make_rig()
    async with rig.app.run_test(size=SIZE) as pilot:
        await settle(rig.app, pilot)
        await pilot.press("ctrl+q")
        await until(lambda: "goodbye" in rig.spoken, pilot)
    assert rig.spoken[-1] == "goodbye"
    assert rig.app.return_code == 0


class _NoMicrophone:
    """A voice seam like VoiceControl on a machine without a microphone."""

    def start(self, notify: object, decoder_after: object = None) -> None:
        notify(NO_MICROPHONE)  # type: ignore[operator]

    def push_to_talk(self) -> str | None:
        return NO_MICROPHONE

    def close(self) -> None:
        pass


async def _one_early_key_run(log: Path) -> list[dict[str, object]]:
    # Utterances last 0.08 s a word, so an answer can cut a notice off while it plays.
    speech = LoggedSpeech(RecordingSpeech(seconds_per_word=0.08), log)
    braille = RecordingBraille()

    def slow_page() -> list[object]:
        import time

        time.sleep(0.05)
        return list(WORDS)

    backend = PresenterReadingBackend(slow_page, braille, speech)  # type: ignore[arg-type]
    app = FingerEyeApp(
        backend,
        InMemoryProfiles([TuiProfile("Ana")]),
        _pin(),
        speech,
        voice=_NoMicrophone(),  # type: ignore[arg-type]
    )
    async with app.run_test(size=SIZE) as pilot:
        await pilot.pause(0.3)  # the title begins, the notices are on their way
        for key in ("n", "m", "plus", "f6"):  # early keys, as a user in a hurry presses them
            await pilot.press(key)
            await asyncio.sleep(0.02)
        await asyncio.to_thread(app.announcer.idle, 10.0)
        await asyncio.sleep(1.5)  # the last notice heard to its end
        await asyncio.to_thread(app.announcer.idle, 10.0)
        await asyncio.sleep(1.5)
    return read_log(log)


def _pin() -> object:
    from app.reading.clinician import InMemoryPin

    return InMemoryPin(PIN)


def test_no_notice_is_lost_to_early_keys_in_20_runs(tmp_path: Path) -> None:
    lost = []
    for run in range(20):
        entries = asyncio.run(_one_early_key_run(tmp_path / f"speech-{run}.jsonl"))
        for notice in ("page ready, 4 words", NO_MICROPHONE):
            if not heard(entries, notice):
                lost.append((run, notice))
    assert lost == []
