"""Inventory x savings per run -> kWh, EUR and kg CO2 per year, per robot and program.

kWh/year = saving_j_per_run x runs_per_unit x units_per_day x days_per_year x robots
/ 3.6e6 / efficiency (``docs/cli.md``). The efficiency turns the mechanical energy the model
saves into electrical energy drawn from the grid (drives, motors), so a smaller efficiency
means a larger saving at the meter. A report made with ``--energy grid`` is already at the
meter: its efficiency is 1.

Next to the saving, ``grid_kwh_per_year`` is the robot's yearly energy from the grid
(:mod:`fleet.grid`: operating hours and power states, or the program's cycle) and
``saving_share_pct`` the saving as a share of it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from krlopt.errors import KrlError

from .grid import grid_energy
from .units import J_PER_KWH

# German industrial electricity, medium voltage, new contracts: VEA Strompreisvergleich H1 2025
# 17.6-18.3 ct/kWh; BDEW Strompreisanalyse 2024/2025 gives the same range for industry.
DEFAULT_PRICE_EUR_PER_KWH = 0.18
# Umweltbundesamt, CO2 emission factor of the German electricity mix 2023: 380 g/kWh.
DEFAULT_CO2_KG_PER_KWH = 0.38
DEFAULT_EFFICIENCY = 1.0  # the thesis' own estimate counts mechanical energy as drawn energy

FLEET_COLUMNS = ["robot_id", "program", "robots", "runs_per_unit", "units_per_day", "days_per_year",
                 "matched", "report_file", "optimized_moves", "saving_j_per_run", "kwh_per_year",
                 "kwh_per_year_min", "kwh_per_year_max", "eur_per_year", "co2_kg_per_year", "energy_model",
                 "grid_kwh_per_year", "saving_share_pct", "note", "line"]
# kwh_per_year_min/max: the moves' worst and best controller variant (robust runs; else kwh_per_year)
TOTAL_KEYS = ("kwh_per_year", "kwh_per_year_min", "kwh_per_year_max", "eur_per_year", "co2_kg_per_year",
              "grid_kwh_per_year")


@dataclass
class FleetResult:
    """Per-row results, their totals and what could not be matched.

    ``rows``: one row per inventory row with :data:`FLEET_COLUMNS`; rows whose program the
    report does not know have ``matched`` False, NaN in the numeric result columns and the
    reason in ``note``. ``totals``: sums over the matched rows of :data:`TOTAL_KEYS`.
    ``warnings``: one sentence each, ``file:line: ...``. ``unknown_programs``: the inventory's
    program names that were not matched, in inventory order, each once.
    """

    rows: pd.DataFrame
    totals: dict[str, float]
    warnings: list[str] = field(default_factory=list)
    unknown_programs: list[str] = field(default_factory=list)
    parameters: dict[str, float] = field(default_factory=dict)

    @property
    def matched_count(self) -> int:
        return int(self.rows["matched"].sum())


def _norm_path(text: str) -> str:
    p = text.strip().replace("\\", "/").lower()
    while p.startswith("./"):
        p = p[2:]
    for suffix in (".src", ".dat"):
        if p.endswith(suffix):
            p = p[: -len(suffix)]
    return p.strip("/")


def looks_like_path(program: str) -> bool:
    """An inventory program given as a path (``R1/Program/Kleben.src``) is matched to ``file``."""
    return "/" in program or "\\" in program or program.lower().endswith((".src", ".dat"))


class _Index:
    """Report rows by program name (casefolded) and by normalised file path, built once."""

    def __init__(self, savings: pd.DataFrame):
        self.by_name: dict[str, list[int]] = {}
        for i, name in enumerate(savings["program"]):
            self.by_name.setdefault(str(name).casefold(), []).append(i)
        self.files = [_norm_path(str(f)) for f in savings["file"]]

    def candidates(self, program: str) -> list[int]:
        """Positions of the report rows ``program`` names (by name, or by path if it is one)."""
        if not looks_like_path(program):
            return self.by_name.get(program.casefold(), [])
        want = _norm_path(program)
        exact = [i for i, f in enumerate(self.files) if f == want]
        return exact or [i for i, f in enumerate(self.files)
                         if f.endswith("/" + want) or want.endswith("/" + f)]


def _robot_matches(savings: pd.DataFrame, files, row: int, robot_id) -> bool:
    """Whether report row ``row`` is robot ``robot_id``'s: the first folder of its file (a plant's
    backup folder or archive, named after the robot) or the backup's ``$ROBNAME`` is the id."""
    want = str(robot_id).strip().casefold()
    first = _norm_path(str(files[row])).split("/")[0]
    ids = {first.casefold(), Path(first).stem.casefold()}
    if "robot_id" in savings.columns and isinstance(savings["robot_id"].iloc[row], str):
        ids.add(savings["robot_id"].iloc[row].strip().casefold())
    return want in ids - {""}


def fleet_table(inventory: pd.DataFrame, savings: pd.DataFrame, price: float = DEFAULT_PRICE_EUR_PER_KWH,
                co2: float = DEFAULT_CO2_KG_PER_KWH, efficiency: float = DEFAULT_EFFICIENCY) -> FleetResult:
    """Join ``inventory`` (:func:`fleet.read_inventory`) with ``savings`` (:func:`fleet.read_savings`).

    ``price`` in EUR/kWh, ``co2`` in kg/kWh, ``efficiency`` in (0, 1]. A program matches the
    report's ``program`` case-insensitively, or, if it looks like a path, the report's ``file``
    (exactly, or one a trailing part of the other). A name found in several report files is
    ambiguous and left unmatched. Unmatched rows are warned about, never counted as 0.
    Raises :class:`krlopt.errors.KrlError` for a parameter out of range.
    """
    if not (math.isfinite(efficiency) and 0 < efficiency <= 1):
        raise KrlError(f"efficiency must be in (0, 1], got {efficiency}")
    for name, value in (("price", price), ("co2", co2)):
        if not (math.isfinite(value) and value >= 0):
            raise KrlError(f"{name} must be a number >= 0, got {value}")
    inv_path = inventory.attrs.get("path", "<inventory>")
    rep_path = savings.attrs.get("path", "<report>")
    n = len(inventory)
    index = _Index(savings)
    files = savings["file"].astype(str).to_numpy()
    position = np.full(n, -1)
    notes = [""] * n
    warnings: list[str] = []
    unknown: list[str] = []
    for i, (program, robot, line) in enumerate(zip(inventory["program"], inventory["robot_id"],
                                                   inventory["line"], strict=True)):
        hits = index.candidates(program)
        if len(hits) > 1:  # a plant: the robot's own backup (its folder/archive name or $ROBNAME)
            hits = [h for h in hits if _robot_matches(savings, files, h, robot)] or hits
        if len(hits) == 1:
            position[i] = hits[0]
            continue
        if not hits:
            notes[i] = f"not in the report {rep_path}"
        else:
            notes[i] = f"ambiguous: in {len(hits)} report files ({', '.join(files[hits])}); give its path"
        warnings.append(f"{inv_path}:{line}: program {program} of robot {robot}: {notes[i]}")
        if program not in unknown:
            unknown.append(program)
    matched = position >= 0
    take = np.where(matched, position, 0)

    def column(name: str) -> np.ndarray:
        values = savings[name].to_numpy(dtype=float)[take] if len(savings) else np.zeros(n)
        return np.where(matched, values, np.nan)

    saving, optimized = column("saving_j_per_run"), column("optimized_moves")
    failed, moves = column("failed_moves"), column("moves")
    report_file = [files[p] if m else None for p, m in zip(take, matched, strict=True)]
    for i in np.flatnonzero(matched & (failed > 0)):
        notes[i] = f"{int(failed[i])} of {int(moves[i])} moves failed in the report"
    factor = (inventory["runs_per_unit"] * inventory["units_per_day"] * inventory["days_per_year"]
              * inventory["robots"]).to_numpy(dtype=float)
    report_models = savings["energy_model"].tolist() if "energy_model" in savings else [""] * len(savings)
    models = [report_models[p] if m and isinstance(report_models[p], str) else ""
              for p, m in zip(take, matched, strict=True)]
    is_grid = np.array([m == "grid" for m in models], dtype=bool)
    eff = np.where(is_grid, 1.0, efficiency)  # grid savings are at the meter already
    kwh = saving * factor / J_PER_KWH / eff

    def range_column(name: str) -> np.ndarray:  # reports from before the robust runs: the saving
        return column(name) if name in savings else saving

    kwh_min = range_column("saving_min_j_per_run") * factor / J_PER_KWH / eff
    kwh_max = range_column("saving_max_j_per_run") * factor / J_PER_KWH / eff
    grid_kwh = np.full(n, np.nan)
    if "cycle_s" in savings:
        grid_kwh, grid_notes = grid_energy(inventory, column("energy_j_per_run"), column("cycle_s"), models,
                                           factor, efficiency)
        grid_kwh = np.where(matched, grid_kwh, np.nan)
        for i in np.flatnonzero(matched):
            if grid_notes[i]:
                notes[i] = "; ".join(x for x in (notes[i], grid_notes[i]) if x)
    with np.errstate(invalid="ignore", divide="ignore"):
        share = np.where(grid_kwh > 0, 100.0 * kwh / grid_kwh, np.nan)
    rows = pd.DataFrame({
        "robot_id": inventory["robot_id"], "program": inventory["program"], "robots": inventory["robots"],
        "runs_per_unit": inventory["runs_per_unit"], "units_per_day": inventory["units_per_day"],
        "days_per_year": inventory["days_per_year"], "matched": matched, "report_file": report_file,
        "optimized_moves": pd.array(optimized, dtype="Int64"),
        "saving_j_per_run": saving, "kwh_per_year": kwh, "kwh_per_year_min": kwh_min,
        "kwh_per_year_max": kwh_max, "eur_per_year": kwh * price,
        "co2_kg_per_year": kwh * co2, "energy_model": models, "grid_kwh_per_year": grid_kwh,
        "saving_share_pct": share, "note": notes, "line": inventory["line"],
    }, index=inventory.index)[FLEET_COLUMNS]
    totals = {key: float(np.nansum(rows[key].to_numpy(dtype=float))) for key in TOTAL_KEYS}
    known = matched & np.isfinite(grid_kwh)
    grid_total = float(grid_kwh[known].sum())
    totals["saving_share_pct"] = (100.0 * float(np.nansum(kwh[known])) / grid_total if grid_total > 0
                                  else float("nan"))
    return FleetResult(rows, totals, warnings, unknown,
                       {"price_eur_per_kwh": price, "co2_kg_per_kwh": co2, "efficiency": efficiency})
