"""A session chart on the Clinician screen: a focusable summary line over a terminal plot.

The plot (textual-plotext) is for the eye; the summary line takes focus, so Tab reaches it and
self-voicing says it, and a braille display follows the cursor to it.
"""

from __future__ import annotations

from textual.app import ComposeResult
from textual.containers import Vertical
from textual_plotext import PlotextPlot

from app.reading.session_charts import Chart
from app.tui.widgets.controls import HelpLine


class ChartSummary(HelpLine):
    """The chart's news in one line; what is said when it gains focus."""


class SessionChart(Vertical):
    """One per-session series: its summary, then its plot (sessions along the x axis)."""

    def __init__(self, chart: Chart) -> None:
        super().__init__(id=f"chart-{chart.key}", classes="session-chart")
        self.chart = chart

    def compose(self) -> ComposeResult:
        yield ChartSummary(self.chart.summary)
        yield PlotextPlot()

    def on_mount(self) -> None:
        c = self.chart
        plt = self.query_one(PlotextPlot).plt
        plt.title(f"{c.title} ({c.unit})")
        plt.xlabel("session")
        if c.values:
            if c.bars:
                plt.bar(list(c.sessions), list(c.values))
            else:
                plt.plot(list(c.sessions), list(c.values), marker="braille")
                plt.scatter(list(c.sessions), list(c.values))
            plt.xticks(list(c.sessions))
            plt.xlim(0.5, max(c.total_sessions, 1) + 0.5)
