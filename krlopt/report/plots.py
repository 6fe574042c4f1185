"""Inline SVG figures of one move for the review page (:mod:`.svg_chart`, no plotting library).

Each function takes a :class:`~krlopt.report.review.MoveCurves` (or the tradeoff points) and
returns one ``<svg>`` element as text with no ids of its own (``prefix`` is kept for callers
that name figures), so several figures can live in one HTML document. Text stays text
(searchable).
"""

from __future__ import annotations

import numpy as np

from .svg_chart import Line, Panel, chart_svg

BEFORE = dict(color="#888888", dash="5,3", width=1.2, label="before (original move)")
AFTER = dict(color="#1f5fbf", dash="", width=1.5, label="after (with via point)")
LIMIT_COLOUR, LIMIT_DASH = "#c0392b", "1.5,2.5"


def _after_t(curves):
    """The time grid of the program with the via (its own when the executed motion differs)."""
    return getattr(curves, "times_after", curves.t)


def _axis_panels(curves, before, after, ylabel: str) -> list[Panel]:
    return [Panel(f"A{i + 1}", "t [s]", ylabel,
                  [Line(curves.t, before[:, i], **BEFORE), Line(_after_t(curves), after[:, i], **AFTER)])
            for i in range(6)]


def angles_svg(curves, prefix: str = "") -> str:
    """Axis angles [deg] over time, before and after, one panel per axis."""
    panels = _axis_panels(curves, curves.q_before, curves.q_after, "angle [deg]")
    return chart_svg(panels, 3, "Axis angles")


def speeds_svg(curves, prefix: str = "") -> str:
    """Axis speeds [deg/s] over time against the ± speed limits, one panel per axis."""
    panels = _axis_panels(curves, curves.qd_before, curves.qd_after, "speed [deg/s]")
    for i, panel in enumerate(panels):
        limit = float(curves.speed_limit_deg_s[i])
        panel.hlines = [(limit, LIMIT_COLOUR, LIMIT_DASH), (-limit, LIMIT_COLOUR, LIMIT_DASH)]
    panels[0].lines.append(Line(np.array([]), np.array([]), LIMIT_COLOUR, LIMIT_DASH, 1.0, "speed limit"))
    return chart_svg(panels, 3, "Axis speeds against their limits")


def _speed_panels(curves, label: str) -> list[Panel]:
    panels = [Panel(f"A{i + 1}, {label}", "t [s]", "speed [deg/s]",
                    [Line(curves.t, curves.qd_before[:, i], **BEFORE),
                     Line(_after_t(curves), curves.qd_after[:, i], **AFTER)]) for i in range(6)]
    for i, panel in enumerate(panels):
        limit = float(curves.speed_limit_deg_s[i])
        panel.hlines = [(limit, LIMIT_COLOUR, LIMIT_DASH), (-limit, LIMIT_COLOUR, LIMIT_DASH)]
    return panels


def variant_speeds_svg(nominal, worst, worst_name: str, prefix: str = "") -> str:
    """Axis speeds [deg/s] against their limits, before and after, of the nominal controller
    model (left) beside those of the worst controller variant ``worst_name`` (right), one row per
    axis on a shared time axis."""
    left, right = _speed_panels(nominal, "nominal"), _speed_panels(worst, worst_name)
    panels = [p for pair in zip(left, right, strict=True) for p in pair]
    panels[0].lines.append(Line(np.array([]), np.array([]), LIMIT_COLOUR, LIMIT_DASH, 1.0, "speed limit"))
    return chart_svg(panels, 2, f"Axis speeds: nominal (left) and the worst variant, {worst_name} (right)",
                     panel_height=110.0)


def power_svg(curves, prefix: str = "") -> str:
    """Summed mechanical power [W] of all axes over time, before and after."""
    kilo = max(np.abs(curves.power_before).max(), np.abs(curves.power_after).max()) > 5e3
    scale, unit = (1e3, "kW") if kilo else (1.0, "W")
    panel = Panel("", "t [s]", f"power [{unit}]",
                  [Line(curves.t, curves.power_before / scale, **BEFORE),
                   Line(_after_t(curves), curves.power_after / scale, **AFTER)],
                  hlines=[(0.0, "#000000", "")])
    return chart_svg([panel], 1, "Summed axis power", panel_height=170.0)


def tradeoff_svg(points, duration_before_s, prefix: str = "") -> str:
    """Best energy [J] against the time the move may take [s]: what each tenth of a second buys."""
    t = np.array([p.duration_s for p in points], dtype=float)
    e = np.array([p.energy_j for p in points], dtype=float)
    lines = [Line(t, e, AFTER["color"], "", 1.5, "best via point at each time budget", markers=True,
                  notes=tuple(f"+{p.slack_s:g} s: {p.saving_pct:.1f} %" for p in points))]
    if duration_before_s is not None and points:
        lines.append(Line(np.array([float(duration_before_s)]), np.array([points[0].energy_original_j]),
                          BEFORE["color"], "", 1.2, "original move", markers=True))
    panel = Panel("", "duration of the move [s]", "energy [J]", lines)
    return chart_svg([panel], 1, "Time against energy", width=520.0, panel_height=170.0)
