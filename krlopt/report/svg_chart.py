"""Line charts as inline SVG text, written directly (no plotting library): panels of curves with
ticks, grid, labels and one legend, for the review page.

Matplotlib took about 2 s per move for the three figures of the review (laying out tick text);
these take milliseconds. Curves longer than :data:`MAX_POINTS` are thinned to the smallest and
largest sample of each stretch, so peaks stay where they are and a page of many moves stays small.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from html import escape

import numpy as np

MAX_POINTS = 160  # per curve, after thinning (the min and max of MAX_POINTS / 2 stretches)
FONT = 'font-family="DejaVu Sans, Arial, sans-serif"'


@dataclass
class Line:
    """One curve: x and y values, stroke colour, dash pattern ('' solid), width, legend label."""

    x: np.ndarray
    y: np.ndarray
    color: str
    dash: str = ""
    width: float = 1.5
    label: str | None = None
    markers: bool = False  # a dot at each point (few-point curves)
    notes: tuple[str, ...] = ()  # a text beside each point (markers only)


@dataclass
class Panel:
    title: str = ""
    xlabel: str = ""
    ylabel: str = ""
    lines: list[Line] = field(default_factory=list)
    hlines: list[tuple[float, str, str]] = field(default_factory=list)  # y, colour, dash


def thin(x: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """At most ``max_points`` samples: the first, the last and each stretch's smallest and largest
    y (in time order), so the drawn curve keeps its peaks."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    n = len(x)
    if n <= max_points:
        return x, y
    edges = np.linspace(0, n, max_points // 2 + 1).astype(int)
    keep = {0, n - 1}
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        if b > a:
            keep.update((a + int(np.argmin(y[a:b])), a + int(np.argmax(y[a:b]))))
    idx = np.array(sorted(keep))
    return x[idx], y[idx]


def nice_ticks(lo: float, hi: float, count: int = 5) -> tuple[list[float], int]:
    """Round tick values inside [lo, hi] (1, 2, 2.5 or 5 times a power of ten apart): the widest
    spacing that still gives ``count - 1`` ticks or more; and the decimals to print them with."""
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
        return [lo], 1
    top = math.floor(math.log10(hi - lo))
    steps = sorted((m * 10.0 ** k for k in range(top - 3, top + 1) for m in (1, 2, 2.5, 5)), reverse=True)

    def ticks_of(step):
        first = math.ceil(lo / step - 1e-9) * step
        return [first + i * step for i in range(int((hi - first) / step + 1e-9) + 1)]

    step = next((s for s in steps if len(ticks_of(s)) >= count - 1), steps[-1])
    power = 10.0 ** math.floor(math.log10(step) + 1e-9)
    decimals = max(0, -math.floor(math.log10(step) + 1e-9)) + (1 if round(step / power, 6) == 2.5 else 0)
    return ticks_of(step), decimals


def _range(values: list[np.ndarray]) -> tuple[float, float]:
    finite = [v[np.isfinite(v)] for v in values if len(v)]
    finite = [v for v in finite if len(v)]
    if not finite:
        return 0.0, 1.0
    lo, hi = min(float(v.min()) for v in finite), max(float(v.max()) for v in finite)
    if hi - lo < 1e-9 * max(1.0, abs(hi)):
        return lo - 1.0, hi + 1.0
    pad = 0.05 * (hi - lo)
    return lo - pad, hi + pad


def _fmt(value: float, decimals: int) -> str:
    text = f"{value:.{decimals}f}"
    return "0" if float(text) == 0 else text.replace("-", "\u2212")


def _text(x, y, text, anchor="middle", size=11, extra="") -> str:
    return (f'<text x="{x:.1f}" y="{y:.1f}" text-anchor="{anchor}" font-size="{size}" {FONT}{extra}>'
            f"{escape(text)}</text>")


def _stroke(color: str, dash: str, width: float) -> str:
    return f'stroke="{color}" stroke-width="{width:g}"' + (f' stroke-dasharray="{dash}"' if dash else "")


def chart_svg(panels: list[Panel], cols: int, title: str = "", width: float = 900.0,
              panel_height: float = 150.0, legend: bool = True) -> str:
    """The panels in a grid of ``cols`` columns, sharing the x range, as one ``<svg>`` element."""
    rows = math.ceil(len(panels) / cols)
    left, right, gap_x, gap_y = 62.0, 12.0, 58.0, 44.0
    top = 26.0 if title else 8.0
    top += 16.0 if any(p.title for p in panels) else 0.0
    entries = {}
    for p in panels:
        for line in p.lines:
            if line.label:
                entries.setdefault(line.label, line)
    bottom = 40.0 + (22.0 if legend and entries else 0.0)
    pw = (width - left - right - gap_x * (cols - 1)) / cols
    ph = panel_height
    height = top + rows * ph + (rows - 1) * gap_y + bottom
    xs = [line.x for p in panels for line in p.lines]
    x_lo, x_hi = _range(xs)
    if all(len(x) for x in xs) and xs:
        x_lo, x_hi = min(float(np.min(x)) for x in xs), max(float(np.max(x)) for x in xs)
        if x_hi <= x_lo:
            x_lo, x_hi = x_lo - 1.0, x_hi + 1.0
        if any(line.markers for p in panels for line in p.lines):
            pad = 0.08 * (x_hi - x_lo)
            x_lo, x_hi = x_lo - pad, x_hi + pad
    x_ticks, x_dec = nice_ticks(x_lo, x_hi)
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {width:.0f} {height:.0f}" '
           f'width="{width:.0f}" height="{height:.0f}" class="chart" role="img" '
           f'aria-label="{escape(title)}">']
    if title:
        out.append(_text(width / 2, 17, title, size=13))
    for k, p in enumerate(panels):
        r, c = divmod(k, cols)
        x0, y0 = left + c * (pw + gap_x), top + r * (ph + gap_y)
        y_lo, y_hi = _range([line.y for line in p.lines] + [np.array([h[0] for h in p.hlines])])
        y_ticks, y_dec = nice_ticks(y_lo, y_hi)

        def sx(v, x0=x0):
            return x0 + (v - x_lo) / (x_hi - x_lo) * pw

        def sy(v, y0=y0, y_lo=y_lo, y_hi=y_hi):
            return y0 + ph - (v - y_lo) / (y_hi - y_lo) * ph

        if p.title:
            out.append(_text(x0 + pw / 2, y0 - 5, p.title, size=11))
        out.append(f'<rect x="{x0:.1f}" y="{y0:.1f}" width="{pw:.1f}" height="{ph:.1f}" fill="none" '
                   'stroke="#444" stroke-width="0.8"/>')
        for t in y_ticks:
            y = sy(t)
            out.append(f'<line x1="{x0:.1f}" y1="{y:.1f}" x2="{x0 + pw:.1f}" y2="{y:.1f}" stroke="#ddd" '
                       'stroke-width="0.5"/>')
            out.append(_text(x0 - 4, y + 3.5, _fmt(t, y_dec), anchor="end", size=10))
        for t in x_ticks:
            x = sx(t)
            out.append(f'<line x1="{x:.1f}" y1="{y0:.1f}" x2="{x:.1f}" y2="{y0 + ph:.1f}" stroke="#ddd" '
                       'stroke-width="0.5"/>')
            if r == rows - 1 or k + cols >= len(panels):
                out.append(_text(x, y0 + ph + 13, _fmt(t, x_dec), size=10))
        if (r == rows - 1 or k + cols >= len(panels)) and p.xlabel:
            out.append(_text(x0 + pw / 2, y0 + ph + 28, p.xlabel, size=11))
        if c == 0 and p.ylabel:
            yc = y0 + ph / 2
            out.append(_text(14, yc, p.ylabel, size=11, extra=f' transform="rotate(-90 14 {yc:.1f})"'))
        for value, color, dash in p.hlines:
            y = sy(value)
            out.append(f'<line x1="{x0:.1f}" y1="{y:.1f}" x2="{x0 + pw:.1f}" y2="{y:.1f}" '
                       f'{_stroke(color, dash, 1.0)}/>')
        for line in p.lines:
            x, y = thin(line.x, line.y)
            ok = np.isfinite(x) & np.isfinite(y)
            pts = " ".join(f"{sx(a):.1f},{sy(b):.1f}" for a, b in zip(x[ok], y[ok], strict=True))
            if pts:
                stroke = _stroke(line.color, line.dash, line.width)
                out.append(f'<polyline points="{pts}" fill="none" {stroke}/>')
            if line.markers:
                for i, (a, b) in enumerate(zip(x[ok], y[ok], strict=True)):
                    out.append(f'<circle cx="{sx(a):.1f}" cy="{sy(b):.1f}" r="3" fill="{line.color}"/>')
                    if i < len(line.notes):
                        out.append(_text(sx(a) + 5, sy(b) - 5, line.notes[i], anchor="start", size=9))
    if legend and entries:
        y = height - 10
        spans = [30 + 6.2 * len(label) + 20 for label in entries]
        x = max(left, (width - sum(spans)) / 2)
        for (label, line), span in zip(entries.items(), spans, strict=True):
            if line.markers and len(line.x) == 1:
                out.append(f'<circle cx="{x + 12:.1f}" cy="{y - 4:.1f}" r="3" fill="{line.color}"/>')
            else:
                out.append(f'<line x1="{x:.1f}" y1="{y - 4:.1f}" x2="{x + 24:.1f}" y2="{y - 4:.1f}" '
                           f'{_stroke(line.color, line.dash, line.width)}/>')
            out.append(_text(x + 30, y, label, anchor="start", size=10))
            x += span
    out.append("</svg>")
    return "\n".join(out)
