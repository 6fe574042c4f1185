"""``calibrate --plot``: measured against fitted axis speeds, one panel per recorded run."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..report.png import save_png

COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")


def plot_calibration(result, path: str | Path) -> None:
    """Write ``path`` (PNG): per run the six axis speeds [deg/s] measured (solid) and as the fitted
    model runs the program (dashed), on the recording's time from the run's departure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = result.fitted
    fig, axes = plt.subplots(len(runs), 1, figsize=(10, 2.8 * len(runs)), squeeze=False)
    for ax, (rec, win, run, model, shift), res in zip(axes[:, 0], runs, result.residuals, strict=True):
        sl = slice(win.first, win.last + 1)
        t = rec.t[sl] - rec.t[win.depart]
        for j in range(6):
            ax.plot(t, rec.qd_deg[sl, j], color=COLOURS[j], lw=0.9, label=f"A{j + 1}")
            ax.plot(np.asarray(model.t) - shift, model.qd[:, j], "--", color=COLOURS[j], lw=0.9)
        ax.axhline(0.0, color="0.6", lw=0.5)
        ax.set_xlim(t[0], t[-1])
        ax.set_ylabel("axis speed [deg/s]")
        ax.set_title(f"{Path(rec.path).name} {run.label}: measured (solid), fitted (dashed); "
                     f"residual {res.rms_deg:.3f} deg RMS, duration "
                     f"{res.duration_measured_s:.3f} s measured, "
                     f"{res.duration_model_s:.3f} s fitted", fontsize=8)
        ax.legend(loc="upper right", fontsize=7, ncol=6)
    axes[-1, 0].set_xlabel("time from the run's departure [s]")
    fig.tight_layout()
    try:
        save_png(fig, path, dpi=110)
    finally:
        plt.close(fig)
