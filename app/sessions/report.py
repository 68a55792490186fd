"""A self-contained HTML report of one user's sessions, with matplotlib plots inlined as SVG.

No external file, script, font or style: the page opens anywhere, offline. Every plot has a text
alternative and the same figures are in a table, so a screen-reader user can read the report too.
"""

from __future__ import annotations

import datetime as dt
import html
import io
import os
import re
from collections.abc import Sequence
from typing import Any

from app.errors import MissingDependency
from app.sessions.calibration import latest_calibrations
from app.sessions.export import private_file
from app.sessions.recognition import recognition_history
from app.sessions.store import SessionStore, iso


def _pyplot() -> Any:
    try:
        import matplotlib
    except ImportError as exc:
        raise MissingDependency("the report needs matplotlib: pip install matplotlib") from exc
    matplotlib.use("Agg")  # no display on the Pi and in CI; SVG is drawn without one
    import matplotlib.pyplot as plt

    return plt


def _svg(
    name: str,
    x: Sequence[int],
    series: dict[str, Sequence[float | None]],
    ylabel: str,
    kind: str = "line",
    xlabel: str = "session",
) -> str:
    plt = _pyplot()
    import matplotlib

    # Text as paths: the page needs no font; a fixed salt keeps the ids the same run to run.
    with matplotlib.rc_context({"svg.hashsalt": "fingereye", "svg.fonttype": "path"}):
        fig, ax = plt.subplots(figsize=(7.0, 2.6), dpi=96)
        try:
            width = 0.8 / max(1, len(series))
            for i, (label, values) in enumerate(series.items()):
                pts = [(xi, v) for xi, v in zip(x, values, strict=True) if v is not None]
                if not pts:
                    continue
                xs, ys = zip(*pts, strict=True)
                if kind == "bar":
                    ax.bar([xi + (i - (len(series) - 1) / 2) * width for xi in xs], ys, width,
                           label=label)  # fmt: skip
                else:
                    ax.plot(xs, ys, marker="o", label=label)
            from matplotlib.ticker import MaxNLocator

            ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # session or week numbers
            if kind == "bar":
                ax.yaxis.set_major_locator(MaxNLocator(integer=True))
            ax.set_xlabel(xlabel)
            ax.set_ylabel(ylabel)
            ax.grid(True, alpha=0.3)
            if len(series) > 1:
                ax.legend(loc="best", fontsize="small")
            fig.tight_layout()
            buf = io.StringIO()
            fig.savefig(buf, format="svg")
        finally:
            plt.close(fig)
    text = buf.getvalue()
    text = text[text.index("<svg") :]  # drop the XML prolog: it is not allowed inside HTML
    # Glyphs and clip paths have ids ("DejaVuSans-31") that every plot repeats; one page may not
    # hold an id twice, so each plot's ids get its own prefix.
    text = re.sub(r'id="([^"]+)"', rf'id="{name}-\1"', text)
    text = re.sub(r'href="#([^"]+)"', rf'href="#{name}-\1"', text)
    return re.sub(r"url\(#([^)]+)\)", rf"url(#{name}-\1)", text)


def _fmt(v: Any, digits: int = 2) -> str:
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    return html.escape(str(v))


def render_report(store: SessionStore, user: str) -> str:
    """The report's HTML text."""
    sessions = store.list_sessions(user=user)
    series = store.user_series(user)
    x = list(range(1, len(sessions) + 1))
    plots: list[tuple[str, str, str]] = []
    if sessions:
        plots = [
            ("Stimulation intensity", "Mean and peak current per session, in mA.",
             _svg("intensity", x, {"mean current": series["mean_current_ma"],
                                   "peak current": series["max_current_ma"]}, "mA")),
            ("Electrode impedance", "Mean impedance per session, in kΩ.",
             _svg("impedance", x, {"impedance": series["mean_impedance_kohm"]}, "kΩ")),
            ("Comfort", "Mean comfort rating per session, 1 to 5.",
             _svg("comfort", x, {"comfort": series["comfort_mean"]}, "rating (1–5)")),
            ("Reading speed", "Words per minute per session.",
             _svg("wpm", x, {"wpm": series["reading_speed_wpm"]}, "words per minute")),
            ("Faults and stops", "Faults, emergency stops and adverse events per session.",
             _svg("faults", x, {"faults": series["faults"],
                                "emergency stops": series["emergency_stops"],
                                "adverse events": series["adverse_events"]}, "count", "bar")),
        ]  # fmt: skip
    rows = "\n".join(
        "<tr>"
        + "".join(
            f"<td>{c}</td>"
            for c in (
                n,
                s.id,
                html.escape(iso(s.started_unix_s)[:16].replace("T", " ")),
                _fmt(s.duration_s / 60, 1),
                html.escape(s.status),
                s.words_presented,
                _fmt(s.reading_speed_wpm, 1),
                _fmt(s.mean_current_ma),
                _fmt(s.max_current_ma),
                _fmt(s.mean_impedance_kohm, 1),
                _fmt(s.comfort_mean, 1),
                s.faults,
                s.emergency_stops,
                s.adverse_events,
            )
        )
        + "</tr>"
        for n, s in enumerate(sessions, 1)
    )
    figures = "\n".join(
        f'<figure><h2>{html.escape(title)}</h2><div role="img" aria-label="{html.escape(alt)}">'
        f"{svg}</div><figcaption>{html.escape(alt)}</figcaption></figure>"
        for title, alt, svg in plots
    )
    calib = latest_calibrations(store.conn, user)
    calib_rows = "\n".join(
        f"<tr><td>{'whole cell' if e is None else f'dot {e}'}</td>"
        f"<td>{v['perception_threshold_ma']:.2f}</td><td>{v['comfort_max_ma']:.2f}</td></tr>"
        for e, v in sorted(calib.items(), key=lambda kv: -1 if kv[0] is None else kv[0])
    )
    calib_table = (
        "<table><thead><tr><th>electrode</th><th>threshold mA</th><th>comfort max mA</th>"
        f"</tr></thead><tbody>{calib_rows}</tbody></table>"
        if calib
        else "<p>Not calibrated yet.</p>"
    )
    tests = recognition_history(store.conn, user)
    test_rows = "\n".join(
        f"<tr><td>{html.escape(iso(float(t['started_unix_s']))[:16])}</td>"  # type: ignore[arg-type]
        f"<td>{html.escape(str(t['kind']))}</td><td>{100 * float(t['accuracy']):.0f} %</td>"  # type: ignore[arg-type]
        f"<td>{_fmt(t['mean_response_s'])}</td></tr>"
        for t in tests
    )
    tests_table = (
        "<table><thead><tr><th>start (UTC)</th><th>kind</th><th>accuracy</th>"
        f"<th>mean response s</th></tr></thead><tbody>{test_rows}</tbody></table>"
        if tests
        else "<p>No tests yet.</p>"
    )
    total_min = sum(s.duration_s for s in sessions) / 60
    made = dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>Finger-Eye sessions of {html.escape(user)}</title>
<style>
body {{ font-family: sans-serif; max-width: 60em; margin: 1em auto; padding: 0 1em; }}
table {{ border-collapse: collapse; font-size: 0.9em; }}
td, th {{ border: 1px solid #999; padding: 0.2em 0.5em; text-align: right; }}
figure {{ margin: 1em 0; }} svg {{ max-width: 100%; height: auto; }}
</style></head><body>
<h1>Finger-Eye sessions of {html.escape(user)}</h1>
<p>{len(sessions)} sessions, {total_min:.0f} minutes in all. Made {made}.</p>
{figures or "<p>No sessions yet.</p>"}
<h2>Sessions</h2>
<table><thead><tr><th>#</th><th>id</th><th>start (UTC)</th><th>minutes</th><th>status</th>
<th>words</th><th>wpm</th><th>mean mA</th><th>peak mA</th><th>impedance kΩ</th><th>comfort</th>
<th>faults</th><th>emergency stops</th><th>adverse events</th></tr></thead>
<tbody>
{rows}
</tbody></table>
<h2>Comfort calibration</h2>
{calib_table}
<h2>Braille-recognition tests</h2>
{tests_table}
</body></html>
"""


def write_report(store: SessionStore, user: str, out: str | os.PathLike[str]) -> int:
    """Write the report (mode 0600); returns how many sessions it covers."""
    text = render_report(store, user)
    with private_file(out) as f:
        f.write(text)
    return len(store.session_ids(user=user))
