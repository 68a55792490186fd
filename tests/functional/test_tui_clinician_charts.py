"""The Clinician screen's session charts: plotted for the eye, summarised for the ear."""

from __future__ import annotations

import time
from pathlib import Path

from textual_plotext import PlotextPlot

from app.reading.clinician import StoredPin
from app.reading.session_charts import charts_for, summarise
from app.sessions import events as ev
from app.sessions.access import ClinicianAccess
from app.sessions.schema import open_database
from app.sessions.writer import SessionLog
from app.tui.screens.clinician import ClinicianScreen
from app.tui.widgets.charts import ChartSummary, SessionChart
from tests.fakes.tui_fakes import PIN, make_rig, run_async, settle

SIZE = (100, 40)


def _log(db: Path, user: str, t0: float, current_ma: float, faults: int) -> None:
    log = SessionLog(db)
    s = log.start(ev.SessionStart(user, "glove-1", {"intensity_ma": current_ma}, "braille", t0))
    for i in range(30):
        s.record(ev.WordPresented(f"w{i}", t_unix_s=t0 + i))
        s.record(ev.ElectrodeSummary(1, current_ma, current_ma + 0.5, 70.0, 40.0, t_unix_s=t0 + i))
    for _ in range(faults):
        s.record(ev.Fault("open", "electrode 1 open", 1, t_unix_s=t0 + 10))
    s.record(ev.ComfortRating(4, t_unix_s=t0 + 5))
    s.record(ev.SessionEnd("ended", t_unix_s=t0 + 30))
    assert log.close()


def _db(tmp_path: Path) -> Path:
    db = tmp_path / "fingereye.sqlite"
    conn = open_database(db)
    ClinicianAccess(conn).set_pin(PIN)
    conn.close()
    t0 = time.time() - 86400
    for day, (ma, faults) in enumerate([(1.5, 0), (2.0, 2), (2.5, 0)]):
        _log(db, "Ana", t0 + day * 3600, ma, faults)
    _log(db, "Ben", t0, 3.0, 1)  # someone else's session: never on Ana's charts
    return db


@run_async
async def test_after_the_pin_the_charts_show_and_tab_says_each_summary(tmp_path: Path) -> None:
    rig = make_rig()
    rig.app.pin_check = StoredPin(_db(tmp_path))
    async with rig.app.run_test(size=SIZE) as pilot:
        await settle(rig.app, pilot)
        await pilot.press("f5")
        await pilot.press(*PIN, "enter")
        await settle(rig.app, pilot)
        screen = rig.app.screen
        assert isinstance(screen, ClinicianScreen)
        assert "Ana: 3 sessions charted below" in rig.spoken[-1]
        charts = list(screen.query(SessionChart))
        assert [c.chart.title for c in charts] == [
            "intensity",
            "impedance",
            "comfort",
            "reading speed",
            "faults",
        ]
        plot = charts[0].query_one(PlotextPlot)
        assert plot.size.height > 5 and plot.size.width > 20  # laid out, not collapsed
        drawn = plot.plt.build()
        assert "intensity (mA)" in drawn and "session" in drawn
        # Tab past the ceilings, Save and Lock to the charts' summaries.
        await pilot.press("tab", "tab", "tab", "tab")
        await settle(rig.app, pilot)
        assert isinstance(rig.app.focused, ChartSummary)
        assert rig.spoken[-1] == "intensity: 3 sessions, from 1.5 to 2.5 milliamps, rising"
        await pilot.press("tab")
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == "impedance: 3 sessions, from 40 to 40 kilohms, steady"
        for _ in range(3):
            await pilot.press("tab")
        await settle(rig.app, pilot)
        assert rig.spoken[-1] == (
            "faults: 3 sessions, 2 in all, at most 2 in one session, 0 in the last"
        )


@run_async
async def test_a_user_with_no_sessions_hears_so_and_gets_no_charts(tmp_path: Path) -> None:
    rig = make_rig(profile_name="Ben")
    db = tmp_path / "fingereye.sqlite"
    conn = open_database(db)
    ClinicianAccess(conn).set_pin(PIN)
    conn.close()
    rig.app.pin_check = StoredPin(db)
    async with rig.app.run_test(size=SIZE) as pilot:
        await settle(rig.app, pilot)
        await pilot.press("f5")
        await pilot.press(*PIN, "enter")
        await settle(rig.app, pilot)
        assert isinstance(rig.app.screen, ClinicianScreen)
        assert "Ben: no sessions logged yet" in rig.spoken[-1]
        assert not list(rig.app.screen.query(SessionChart))


def test_summaries_say_count_range_and_trend() -> None:
    assert summarise("comfort", "out of 5", [4.0, 3.0], 2, False) == (
        "comfort: 2 sessions, from 4 to 3 out of 5, falling"
    )
    assert summarise("reading speed", "words per minute", [60.0], 3, False) == (
        "reading speed: 1 of 3 sessions, 60 words per minute"
    )
    assert summarise("impedance", "kilohms", [], 2, False) == "impedance: no data in 2 sessions"
    assert summarise("faults", "faults", [0.0, 0.0], 2, True) == "faults: 2 sessions, none"
    series = {"session_id": [7, 9], "mean_current_ma": [None, 2.0], "faults": [0, 1]}
    intensity = charts_for(series)[0]
    assert (intensity.sessions, intensity.values) == ((2,), (2.0,))
