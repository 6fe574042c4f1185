"""The robot's yearly energy from the grid, and a saving as a share of it.

A robot draws power in four states (``[power]`` of the robot description; default the Skoda
body-shop figures, domain.md section 9): moving, holding (servo on, brakes released), brakes
applied and bus off. Per inventory row:

* with ``hours_per_year``: hours x (moving_share x P_moving + holding_share x P_holding +
  brakes_share x P_brakes + the rest x P_bus_off). Without ``moving_share``, the program's
  cycle gives it (runs per year x cycle_s / hours); without ``holding_share``, the rest of the
  time after moving and brakes applied is holding;
* without ``hours_per_year``: the program's cycle only, runs per year x its grid energy per
  run (the moving time; idle time is not in the inventory, the note says so).

P_moving is the program's mean grid power over its moves: from the report's grid energies
(``--energy grid``), else P_holding + its gear-side energies / efficiency per second of motion.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .units import J_PER_KWH


def default_power():
    """The power states of the default robot description (:func:`krlopt.motion.grid.load_power`)."""
    from krlopt.motion.grid import load_power
    from krlopt.robot.description import load_robot

    return load_power(load_robot(None))


def grid_energy(rows: pd.DataFrame, energy_j, cycle_s, models, runs_per_year, efficiency: float,
                power=None) -> tuple[np.ndarray, list[str]]:
    """Yearly grid kWh (n,) of each row's robots and a note per row ('' or why it is partial).

    ``rows`` has the inventory's state columns; ``energy_j``/``cycle_s``/``models`` (n,) are the
    program's energy per run, cycle and energy model from the report; ``runs_per_year`` (n,)
    counts all the row's robots.
    """
    power = power or default_power()
    n = len(rows)
    energy_j = np.asarray(energy_j, dtype=float)
    cycle = np.asarray(cycle_s, dtype=float)
    is_grid = np.array([m == "grid" for m in models])
    with np.errstate(invalid="ignore", divide="ignore"):
        p_move = np.where(is_grid, energy_j / cycle, power.holding_w + energy_j / efficiency / cycle)
        per_run = np.where(is_grid, energy_j, energy_j / efficiency + power.holding_w * cycle)
    robots = rows["robots"].to_numpy(dtype=float)
    hours = rows["hours_per_year"].to_numpy(dtype=float) if "hours_per_year" in rows else np.full(n, np.nan)
    out = np.full(n, np.nan)
    notes = [""] * n
    for i in range(n):
        if np.isfinite(hours[i]):
            seconds = hours[i] * 3600.0
            moving = rows["moving_share"].iloc[i] if "moving_share" in rows else np.nan
            if not np.isfinite(moving):
                moving = min(1.0, runs_per_year[i] / robots[i] * cycle[i] / seconds) if seconds > 0 else 0.0
            brakes = rows["brakes_share"].iloc[i] if "brakes_share" in rows else np.nan
            brakes = 0.0 if not np.isfinite(brakes) else brakes
            holding = rows["holding_share"].iloc[i] if "holding_share" in rows else np.nan
            holding = max(0.0, 1.0 - moving - brakes) if not np.isfinite(holding) else holding
            off = max(0.0, 1.0 - moving - brakes - holding)
            pm = p_move[i] if np.isfinite(p_move[i]) else power.holding_w
            if not np.isfinite(moving):
                out[i], notes[i] = np.nan, "no moving share and no cycle in the report"
                continue
            watts = (moving * pm + holding * power.holding_w + brakes * power.brakes_applied_w
                     + off * power.bus_off_w)
            out[i] = robots[i] * seconds * watts / J_PER_KWH
        elif np.isfinite(per_run[i]):
            out[i] = runs_per_year[i] * per_run[i] / J_PER_KWH
            notes[i] = "grid kWh: its moves only (no hours_per_year)"
    return out, notes
