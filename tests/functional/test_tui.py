"""The TUI driven by keys through Textual's pilot: screens, focus, announcements, the glove."""

from __future__ import annotations

import itertools
import time

import pytest

from app.presenter import Pacing
from app.reading.backend import Tracking
from app.tui import keymap
from app.tui.screens.clinician import ClinicianPinScreen, ClinicianScreen
from app.tui.screens.comfort import ComfortScreen
from app.tui.screens.help import HelpScreen
from app.tui.screens.profiles import ProfilesScreen
from app.tui.screens.reading import ReadingScreen
from tests.fakes.tui_fakes import PIN, SlowSpeech, make_rig, run_async, settle, until

SIZE = (100, 40)
READING_FOCUS_ORDER = [
    "play",
    "repeat",
    "spell",
    "previous",
    "next",
    "next_line",
    "mode",
    "speed",
    "intensity",
    "braille-code",
    "emergency",
]


@run_async
async def test_start_speaks_the_screen_and_the_focused_control_with_the_cursor_on_it() -> None:
    rig = make_rig()
    async with rig.app.run_test(size=SIZE) as pilot:
        await until(lambda: rig.backend.state().loaded, pilot)
        await settle(rig.app, pilot)
        assert isinstance(rig.app.screen, ReadingScreen)
        assert rig.app.focused is not None and rig.app.focused.id == "play"
        assert (
            rig.spoken[0] == "Reading screen. P starts and pauses, F1 lists every key. "
            "Play, button, key P"
        )
        assert "page ready, 4 words" in rig.spoken
        region = rig.app.focused.content_region
        assert rig.app.cursor_position == (region.x, region.y)


@run_async
async def test_tab_and_down_move_focus_in_reading_order_and_the_cursor_follows() -> None:
    rig = make_rig()
    async with rig.app.run_test(size=SIZE) as pilot:
        await settle(rig.app, pilot)
        seen, cursors = [], []
        for _ in READING_FOCUS_ORDER:
            seen.append(rig.app.focused.id)  # type: ignore[union-attr]
            cursors.append(rig.app.cursor_position)
            await pilot.press("tab")
        assert seen == READING_FOCUS_ORDER
        assert len(set(cursors)) == len(cursors)  # the cursor moved to every control
        assert rig.app.focused.id == "play"  # type: ignore[union-attr]  # wraps round
        await pilot.press("down", "down")
        assert rig.app.focused.id == "spell"  # type: ignore[union-attr]
        await pilot.press("up")
        assert rig.app.focused.id == "repeat"  # type: ignore[union-attr]
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "Repeat, button, key R"
        region = rig.app.focused.content_region  # type: ignore[union-attr]
        assert rig.app.cursor_position == (region.x, region.y)


@pytest.mark.parametrize("key", ["space", "enter"])
@run_async
async def test_space_and_enter_activate_a_button_and_words_reach_the_glove(key: str) -> None:
    rig = make_rig()
    async with rig.app.run_test(size=SIZE) as pilot:
        await until(lambda: rig.backend.state().loaded, pilot)
        await pilot.press(key)  # on Play
        await until(lambda: rig.backend.state().tracking is Tracking.END, pilot)
        shown = [s for s in rig.braille.shown if s.cells]
        assert [s.text for s in shown] == ["This", "is", "a", "lot"]
        assert shown[0].cells == (0x20, 0x39)
        # Ana's 300 wpm, paced by the presenter: a word's cells, then the gap after it
        pacing = Pacing.for_wpm(300)
        for a, b in itertools.pairwise(shown):
            least = pacing.word_cells_s(len(a.cells)) + pacing.word_gap_s
            assert b.t_s - a.t_s >= least * 0.9
        assert rig.braille.shown[-1].cells == ()  # blank at the end of the page
        await settle(rig.app, pilot)
        assert "reading" in rig.spoken and rig.spoken[-1] == "end of page"
        assert str(rig.app.screen.query_one("#word").render()) == "Word: lot"


@run_async
async def test_keys_switch_screens_and_escape_goes_back() -> None:
    rig = make_rig()
    async with rig.app.run_test(size=SIZE) as pilot:
        await settle(rig.app, pilot)
        await pilot.press("f3")
        await settle(rig.app, pilot)
        assert isinstance(rig.app.screen, ProfilesScreen)
        assert rig.spoken[-1].startswith("Profiles screen. 2 profiles on this device, Ana in use")
        assert ". Ana, in use, button, braille, " in rig.spoken[-1]  # the focused profile
        await pilot.press("f4")
        await settle(rig.app, pilot)
        assert isinstance(rig.app.screen, ComfortScreen)
        assert rig.spoken[-1].startswith("Comfort screen.")
        await pilot.press("escape")
        await settle(rig.app, pilot)
        assert isinstance(rig.app.screen, ReadingScreen)
        assert rig.spoken[-1].startswith("Reading screen.")
        await pilot.press("f5")
        await settle(rig.app, pilot)
        assert isinstance(rig.app.screen, ClinicianPinScreen)
        assert (
            rig.spoken[-1] == "Clinician PIN screen. type the PIN and press Enter. "
            "PIN, password edit, empty"
        )
        await pilot.press("f2")
        await settle(rig.app, pilot)
        assert isinstance(rig.app.screen, ReadingScreen)
        await pilot.press("escape")
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "Reading is the first screen. Control Q quits"


@run_async
async def test_f1_lists_and_speaks_every_key() -> None:
    rig = make_rig()
    async with rig.app.run_test(size=SIZE) as pilot:
        await settle(rig.app, pilot)
        await pilot.press("f1")
        await settle(rig.app, pilot)
        assert isinstance(rig.app.screen, HelpScreen)
        # A short title and the first line, not the whole list in one utterance.
        n = len(keymap.help_lines())
        assert rig.spoken[-1].startswith(f"Help screen. {n} lines, one per key.")
        assert rig.spoken[-1].endswith(keymap.help_lines()[0])
        assert len(rig.spoken[-1].split()) < 50
        lines = [str(w.render()) for w in rig.app.screen.query("HelpLine")]
        assert lines == keymap.help_lines()
        for k in range(1, 12):  # Down reads the list line by line, each line said on focus
            await pilot.press("down")
            await settle(rig.app, pilot)
            assert rig.spoken[-1] == keymap.help_lines()[k]
        # Type-ahead: F1 then Q is the line about quitting (2 key presses).
        await pilot.press("f1", "q")
        await settle(rig.app, pilot)
        assert rig.spoken[-1].endswith("Control Q: Quit Finger-Eye")
        assert rig.app.screen.focused.text == "Control Q: Quit Finger-Eye"  # type: ignore[union-attr]


def test_every_key_has_a_binding_with_an_id_and_a_description_and_no_key_is_taken_twice() -> None:
    from app.tui.app import FingerEyeApp

    bindings = FingerEyeApp.BINDINGS
    ids = [b.id for b in bindings]  # type: ignore[union-attr]
    assert all(ids) and len(set(ids)) == len(ids)
    assert all(b.description for b in bindings)  # type: ignore[union-attr]
    keys = [k for b in bindings for k in b.key.split(",")]  # type: ignore[union-attr]
    assert len(set(keys)) == len(keys)
    stop = next(b for b in bindings if b.id == "stop")  # type: ignore[union-attr]
    assert stop.priority  # type: ignore[union-attr]


@run_async
async def test_intensity_changes_are_announced_and_bounded_by_the_ceiling() -> None:
    rig = make_rig()  # Ana: 2 mA, clinician ceiling 4 mA
    async with rig.app.run_test(size=SIZE) as pilot:
        await settle(rig.app, pilot)
        await pilot.press("plus")
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "intensity 2.5 milliamps"
        rig.app.screen.query_one("#intensity").focus()
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == (
            "Intensity, 2.5 milliamps of at most 4 milliamps, setting, Left and Right change it"
        )
        for _ in range(6):
            await pilot.press("right")
        await settle(rig.app, pilot)
        assert rig.backend.state().intensity_ma == 4.0
        assert rig.spoken[-1] == "limit: ceiling 4 milliamps"
        await pilot.press("left", "minus")
        await settle(rig.app, pilot)
        assert rig.backend.state().intensity_ma == 3.0
        assert rig.spoken[-1] == "intensity 3 milliamps"


@run_async
async def test_digits_set_the_intensity_level_and_control_c_says_how_to_quit() -> None:
    rig = make_rig()  # Ana: ceiling 4 mA
    async with rig.app.run_test(size=SIZE) as pilot:
        await settle(rig.app, pilot)
        await pilot.press("5")
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "intensity 2 milliamps"  # half of 4 mA: already there, said
        await pilot.press("0")
        await settle(rig.app, pilot)
        assert rig.backend.state().intensity_ma == 4.0
        assert rig.spoken[-1] == "intensity 4 milliamps"
        await pilot.press("1")
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "intensity 0.5 milliamps"
        await pilot.press("ctrl+c")
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "Control C does not quit: press Control Q to quit"
        assert rig.app.is_running


@run_async
async def test_mode_and_speed_settings_speak_their_new_value() -> None:
    rig = make_rig()
    async with rig.app.run_test(size=SIZE) as pilot:
        await settle(rig.app, pilot)
        rig.app.screen.query_one("#mode").focus()
        await pilot.press("space")
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "mode audio"
        await pilot.press("m")
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "mode both"
        await pilot.press("full_stop")
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "speed 310 words per minute"
        assert "Speed: 310 words per minute" in str(rig.app.screen.query_one("#speed").render())


@run_async
async def test_audio_mode_speaks_the_words_and_leaves_the_glove_blank() -> None:
    rig = make_rig(profile_name="Ben")  # audio, 120 wpm
    async with rig.app.run_test(size=SIZE) as pilot:
        await until(lambda: rig.backend.state().loaded, pilot)
        await pilot.press("p")
        await until(lambda: "is" in rig.spoken, pilot)
        await pilot.press("p")  # pause
        await settle(rig.app, pilot)
        words = [t for t in rig.spoken if t in ("This", "is", "a", "lot")]
        assert words[:2] == ["This", "is"]
        assert not [s for s in rig.braille.shown if s.cells]
        assert rig.spoken[-1] == "paused"


@run_async
async def test_emergency_stop_works_while_typing_a_pin_and_blanks_the_glove() -> None:
    rig = make_rig()
    async with rig.app.run_test(size=SIZE) as pilot:
        await until(lambda: rig.backend.state().loaded, pilot)
        await pilot.press("p")
        await until(lambda: any(s.cells for s in rig.braille.shown), pilot)
        await pilot.press("f5", "1", "2")
        await pilot.press("ctrl+x")
        t_stop = time.monotonic()
        await settle(rig.app, pilot)
        st = rig.backend.state()
        assert not st.playing and not st.stimulation_on
        assert rig.braille.shown[-1].cells == ()
        assert not [s for s in rig.braille.shown if s.cells and s.t_s > t_stop]
        assert rig.spoken[-1] == "emergency stop, stimulation off. Press P to read again"
        assert rig.app.screen.query_one("#pin").value == "12"  # the key did not type into it
        await pilot.press("f2")
        await settle(rig.app, pilot)
        status = str(rig.app.screen.query_one("#status").render())
        assert status == "Status: STOPPED: stimulation off (P reads again)"
        await pilot.press("p")  # read again, then stop with the on-screen button and Space
        await until(lambda: rig.backend.state().stimulation_on, pilot)
        rig.app.screen.query_one("#emergency").focus()
        await pilot.press("space")
        assert not rig.backend.state().stimulation_on


@run_async
async def test_clinician_pin_then_a_lower_ceiling_clamps_the_intensity() -> None:
    rig = make_rig()
    async with rig.app.run_test(size=SIZE) as pilot:
        await settle(rig.app, pilot)
        await pilot.press("plus", "plus", "plus", "plus")  # Ana to 4 mA (her ceiling)
        await pilot.press("f5")
        await pilot.press(*"1111", "enter")
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "wrong PIN, 2 tries left"
        assert isinstance(rig.app.screen, ClinicianPinScreen)
        await pilot.press(*PIN, "enter")
        await settle(rig.app, pilot)
        assert isinstance(rig.app.screen, ClinicianScreen)
        assert rig.spoken[-1].startswith("Clinician screen.")
        assert rig.app.focused.id == "ceiling-ma"  # type: ignore[union-attr]
        await pilot.press("left", "left")
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "maximum intensity 3 milliamps"
        await pilot.press("tab", "tab", "space")  # Save ceilings
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "saved: maximum intensity 3 milliamps, maximum session 30 minutes"
        assert rig.profiles.get("Ana").max_intensity_ma == 3.0
        assert rig.profiles.get("Ana").intensity_ma == 2.0  # saved value, below the new ceiling
        st = rig.backend.state()
        assert st.limit_ma == 3.0 and st.intensity_ma <= 3.0
        await pilot.press("plus", "plus", "plus")
        assert rig.backend.state().intensity_ma == 3.0


@run_async
async def test_three_wrong_pins_lock_clinician_access() -> None:
    rig = make_rig()
    async with rig.app.run_test(size=SIZE) as pilot:
        await settle(rig.app, pilot)
        await pilot.press("f5")
        for _ in range(3):
            await pilot.press(*"0000", "enter")
        await pilot.press(*PIN, "enter")
        await settle(rig.app, pilot)
        assert isinstance(rig.app.screen, ClinicianPinScreen)
        assert rig.spoken[-1].startswith("locked, try again in")


@run_async
async def test_activating_a_profile_applies_and_announces_it() -> None:
    rig = make_rig()
    async with rig.app.run_test(size=SIZE) as pilot:
        await settle(rig.app, pilot)
        await pilot.press("f3", "down")
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "Ben, button, audio, 120 words per minute, grade 2 UEB, 2 of 2"
        await pilot.press("space")
        await settle(rig.app, pilot)
        st = rig.backend.state()
        assert (st.profile, st.mode.value, st.speed_wpm) == ("Ben", "audio", 120)
        assert rig.spoken[-1] == (
            "profile Ben: mode audio, speed 120 words per minute, intensity 2 milliamps, "
            "braille grade 2 UEB"
        )
        assert str(rig.app.focused.label) == "Ben, in use"  # type: ignore[union-attr]


@run_async
async def test_comfort_marks_are_saved_to_the_profile() -> None:
    rig = make_rig()
    async with rig.app.run_test(size=SIZE) as pilot:
        await settle(rig.app, pilot)
        await pilot.press("f4")
        await settle(rig.app, pilot)
        assert rig.app.focused.id == "intensity"  # type: ignore[union-attr]
        await pilot.press("left", "left")  # 1 mA: felt
        await pilot.press("tab", "enter")  # Mark as perception threshold
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "perception threshold 1 milliamps, not yet saved"
        await pilot.press("shift+tab", *["right"] * 5, "tab", "tab", "space")  # 3.5 mA: enough
        await pilot.press("tab", "space")  # Save to profile
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "saved to profile Ana"
        ana = rig.profiles.get("Ana")
        assert (ana.threshold_ma, ana.comfort_max_ma, ana.intensity_ma) == (1.0, 3.5, 3.5)
        assert rig.backend.state().limit_ma == 3.5  # the comfort maximum now bounds reading


@run_async
async def test_self_voicing_off_silences_the_interface_but_not_the_reading() -> None:
    rig = make_rig(profile_name="Ben")
    async with rig.app.run_test(size=SIZE) as pilot:
        await until(lambda: rig.backend.state().loaded, pilot)
        await settle(rig.app, pilot)
        await pilot.press("f9")
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "self-voicing off"
        before = len(rig.spoken)
        await pilot.press("tab", "plus", "f3", "f2", "p")
        await until(lambda: "This" in rig.spoken, pilot)
        await pilot.press("p")
        await settle(rig.app, pilot)
        assert "This" in rig.spoken[before:]  # audio mode still reads the words
        assert not [t for t in rig.spoken[before:] if t not in ("This", "is", "a", "lot")]
        await pilot.press("f9")
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "self-voicing on"


@run_async
async def test_no_self_voicing_never_speaks_the_interface() -> None:
    rig = make_rig(self_voicing=False)
    async with rig.app.run_test(size=SIZE) as pilot:
        await until(lambda: rig.backend.state().loaded, pilot)
        await pilot.press("tab", "plus", "f1", "f2", "ctrl+x")
        await settle(rig.app, pilot)
        assert rig.spoken == []
        assert rig.backend.state().intensity_ma == 2.5


@run_async
async def test_the_interface_stays_responsive_while_speech_blocks() -> None:
    slow = SlowSpeech(render_s=3.0)
    rig = make_rig(speech=slow, profile_name="Ben")  # audio: every utterance renders for 3 s
    async with rig.app.run_test(size=SIZE) as pilot:
        await until(lambda: rig.backend.state().loaded, pilot)
        await pilot.press("p")
        await until(lambda: rig.backend.state().playing, pilot)
        t0 = time.monotonic()
        await pilot.press("f3")
        await until(lambda: isinstance(rig.app.screen, ProfilesScreen), pilot)
        assert time.monotonic() - t0 < 1.5  # not held up by a 3 s render (even when loaded)
        await pilot.press("ctrl+x")
        assert not rig.backend.state().stimulation_on


@run_async
async def test_a_page_that_cannot_be_read_is_said_and_the_app_keeps_working() -> None:
    def broken() -> list:  # type: ignore[type-arg]
        raise RuntimeError("camera unplugged")

    rig = make_rig(loader=broken)
    async with rig.app.run_test(size=SIZE) as pilot:
        await until(lambda: rig.backend.state().tracking is Tracking.FAILED, pilot)
        await settle(rig.app, pilot)
        assert "error: camera unplugged" in rig.spoken  # news is never dropped by the title
        tracking = str(rig.app.screen.query_one("#tracking").render())
        assert tracking == "Tracking: page could not be read (camera unplugged)"
        await pilot.press("f3")
        assert isinstance(rig.app.screen, ProfilesScreen)


@run_async
async def test_quit_ends_the_app_and_the_reading_worker() -> None:
    rig = make_rig()
    async with rig.app.run_test(size=SIZE) as pilot:
        await settle(rig.app, pilot)
        await pilot.press("ctrl+q")
        await pilot.pause()
    assert rig.app.return_value == 0
    assert rig.app._stop_reading.is_set()


@run_async
async def test_on_an_80_by_24_terminal_focus_scrolls_every_control_into_view() -> None:
    rig = make_rig()
    async with rig.app.run_test(size=(80, 24)) as pilot:
        await until(lambda: rig.backend.state().loaded, pilot)
        for expected in READING_FOCUS_ORDER:
            focused = rig.app.focused
            assert focused is not None and focused.id == expected
            # Scrolling the control into view and moving the cursor after it take a few
            # refreshes on a loaded machine: wait for both to settle, then judge them.
            await until(
                lambda f=focused: (
                    0 < f.content_region.y < 23
                    and rig.app.cursor_position == (f.content_region.x, f.content_region.y)
                ),
                pilot,
            )
            region = focused.content_region
            assert 0 < region.y < 23, f"{expected} is off the screen"
            assert rig.app.cursor_position == (region.x, region.y)
            await pilot.press("tab")
