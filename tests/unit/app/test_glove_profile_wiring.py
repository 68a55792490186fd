"""A stored profile's electrode gains reach the glove driver on every path the app opens it."""

from __future__ import annotations

import argparse

import pytest

from app import paths
from app.commands.glove import open_glove, profile_stimulation
from app.errors import BadInput
from app.reading.backend import ReadingMode, ReadingSettings
from app.reading.presenter_backend import glove_settings
from app.reading.store_profiles import StoreProfiles, to_tui
from drivers.glove.settings import StimulationSettings
from profiles.model import Profile
from profiles.store import ProfileStore

GAINS = (1.0, 0.5, 0.0, 1.0, 0.25, 1.0)


def store_profile(**settings: object) -> None:
    store = ProfileStore.open(paths.database_path())
    try:
        store.create(Profile(name="ana", **settings))  # type: ignore[arg-type]
    finally:
        store.close()


def reading(gains: tuple[float, ...] | None) -> ReadingSettings:
    return ReadingSettings(ReadingMode.BRAILLE, 60, 2.0, 3.0, "ana", electrode_gains=gains)


def test_glove_settings_carry_the_gains() -> None:
    stim = glove_settings(StimulationSettings(), reading(GAINS))
    assert stim.electrode_gains == GAINS
    assert stim.electrode_limit_ma(1, 6) == pytest.approx(1.5)
    # Gains all 1 are no gains: such a profile suits a glove of six or eight electrodes.
    assert glove_settings(stim, reading((1.0,) * 6)).electrode_gains is None
    # None keeps what the glove has (the in-memory profiles set none).
    assert glove_settings(stim, reading(None)).electrode_gains == GAINS


def test_the_stored_profile_maps_its_gains_to_the_app() -> None:
    store_profile(intensity_ma=2.0, electrode_gains=GAINS)
    profiles = StoreProfiles(paths.database_path())
    try:
        tui = profiles.get("ana")
        assert tui.electrode_gains == GAINS
        assert tui.reading_settings().electrode_gains == GAINS
        # A save that changes the gains stores them (a user setting, not a ceiling).
        profiles.save(tui.replace(electrode_gains=(1.0,) * 5 + (0.5,)))
        assert profiles.get("ana").electrode_gains == (1.0,) * 5 + (0.5,)
    finally:
        profiles.close()
    assert to_tui(Profile(name="x")).electrode_gains == (1.0,) * 6


def test_open_glove_with_a_profile_applies_its_limits_intensity_and_gains() -> None:
    store_profile(intensity_ma=2.5, comfort_max_ma=3.0, electrode_gains=GAINS)
    stim, intensity = profile_stimulation("ana")
    assert (stim.max_current_ma, intensity, stim.electrode_gains) == (3.0, 2.5, GAINS)
    glove = open_glove(None, "ana")
    try:
        assert glove.driver.electrode_gains == GAINS
        assert glove.driver.limit_ma == 3.0 and glove.driver.target_ma == 2.5
    finally:
        glove.close()
    with pytest.raises(BadInput, match="no profile named 'nobody'"):
        open_glove(None, "nobody")


def test_a_profile_with_eight_gains_is_refused_by_a_six_electrode_glove() -> None:
    store_profile(electrode_gains=(1.0,) * 7 + (0.5,))
    with pytest.raises(BadInput, match="8 electrode gains for a glove with 6 electrodes"):
        open_glove(None, "ana")


def test_follow_mode_presents_on_the_profiles_glove() -> None:
    from app.commands.follow import _presenter_for

    store_profile(intensity_ma=2.0, electrode_gains=GAINS)
    args = argparse.Namespace(
        dry_run=False, mode="braille", bus=None, profile="ana", wpm=120.0, json=False
    )
    live = _presenter_for(args)
    try:
        assert live.braille.driver.electrode_gains == GAINS  # type: ignore[attr-defined]
    finally:
        live.close()  # type: ignore[attr-defined]
