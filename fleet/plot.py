"""Bar chart of the largest savings: horizontal bars in kWh/year, one per robot and program."""

from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from krlopt.report.png import save_png

from .compute import FleetResult
from .output import top_rows

DEFAULT_TOP = 15


def plot_savings(result: FleetResult, path: Path | str, top: int | None = None) -> int:
    """Write a PNG of the ``top`` (default 15) largest matched rows; returns the number of bars.

    Uses the Agg canvas directly (no pyplot, no display). Written atomically.
    """
    rows = top_rows(result, top or DEFAULT_TOP)
    rows = rows[rows["kwh_per_year"] > 0].iloc[::-1]  # largest at the top
    labels = [f"{r.robot_id} / {r.program}" + (f" (x{r.robots})" if r.robots > 1 else "")
              for r in rows.itertuples()]
    fig = Figure(figsize=(8, 1.2 + 0.4 * max(len(rows), 1)), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    total = result.totals["kwh_per_year"]
    if len(rows):
        bars = ax.barh(labels, rows["kwh_per_year"].to_numpy(dtype=float), color="tab:green")
        ax.bar_label(bars, labels=[f"{v:.1f}" for v in rows["kwh_per_year"]], padding=3, fontsize=8)
        ax.margins(x=0.15)
    else:
        ax.text(0.5, 0.5, "no savings to show", ha="center", va="center", transform=ax.transAxes)
        ax.set_yticks([])
    ax.set_xlabel("saving [kWh/year]")
    ax.set_title(f"Largest savings (fleet total {total:.1f} kWh/year)", fontsize=10)
    ax.grid(axis="x", alpha=0.3)
    save_png(fig, path, dpi=100)
    return len(rows)
