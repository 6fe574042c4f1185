"""A :class:`fleet.compute.FleetResult` as JSON document, text table and CSV file."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from krlopt.emit.write import write_atomic

from .compute import FLEET_COLUMNS, FleetResult

JSON_ROW_COLUMNS = [c for c in FLEET_COLUMNS if c != "line"]  # the line is for error messages


def _plain(value):
    """numpy / pandas scalars -> int, float, bool, str or None (NaN, NA -> None)."""
    if value is None or value is pd.NA:
        return None
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def to_document(result: FleetResult) -> dict:
    """``{"rows": [...], "total": {...}, "warnings": [...], "unknown_programs": [...], "parameters"}``.

    Every number is a plain int or float; unmatched rows have null results.
    """
    rows = [{k: _plain(v) for k, v in rec.items()}
            for rec in result.rows[JSON_ROW_COLUMNS].to_dict("records")]
    return {
        "rows": rows,
        "total": {k: _plain(v) for k, v in result.totals.items()},
        "warnings": list(result.warnings),
        "unknown_programs": list(result.unknown_programs),
        "parameters": dict(result.parameters),
    }


def top_rows(result: FleetResult, top: int | None) -> pd.DataFrame:
    """The ``top`` matched rows with the largest kWh/year, largest first (all rows if None)."""
    if top is None:
        return result.rows
    matched = result.rows[result.rows["matched"]]
    return matched.sort_values("kwh_per_year", ascending=False, kind="stable").head(top)


def _num(value, digits: int) -> str:
    value = _plain(value)
    return "-" if value is None else f"{value:.{digits}f}"  # no thousands separator: 4,560 reads 4.56


def format_table(result: FleetResult, top: int | None = None) -> str:
    """A plain-text table, one line per row, then the totals (all rows, or the ``top`` largest)."""
    rows = top_rows(result, top)
    head = ["robot_id", "program", "robots", "J/run", "kWh/year", "EUR/year", "kg CO2/year",
            "grid kWh/year", "share %", "note"]
    body = [[str(r.robot_id), str(r.program), str(r.robots), _num(r.saving_j_per_run, 1),
             _num(r.kwh_per_year, 2), _num(r.eur_per_year, 2), _num(r.co2_kg_per_year, 1),
             _num(r.grid_kwh_per_year, 0), _num(r.saving_share_pct, 2), r.note]
            for r in rows.itertuples()]
    t = result.totals
    matched = result.rows["matched"]
    robots = int(result.rows.loc[matched, "robots"].sum())
    total = ["total", f"{int(matched.sum())} of {len(matched)} rows", str(robots), "",
             _num(t["kwh_per_year"], 2), _num(t["eur_per_year"], 2), _num(t["co2_kg_per_year"], 1),
             _num(t.get("grid_kwh_per_year"), 0), _num(t.get("saving_share_pct"), 2), ""]
    table = [head, *body, total]
    numeric = {2, 3, 4, 5, 6, 7, 8}
    widths = [max(len(row[c]) for row in table) for c in range(len(head))]

    def fmt(row):
        cells = [cell.rjust(w) if c in numeric else cell.ljust(w)
                 for c, (cell, w) in enumerate(zip(row, widths, strict=True))]
        return "  ".join(cells).rstrip()

    rule = "  ".join("-" * w for w in widths[:-1]) + "  " + "-" * max(4, widths[-1])
    models = sorted({m for m in result.rows["energy_model"] if isinstance(m, str) and m})
    footer = (f"energy model of the savings: {', '.join(models) or 'not in the report'}; grid kWh/year: the "
              "robot's energy from the grid (hours and power states, or the program's cycle)")
    return "\n".join([fmt(head), rule, *map(fmt, body), rule, fmt(total), footer]) + "\n"


def write_csv(result: FleetResult, path: Path | str) -> None:
    """The per-robot/program CSV (``,`` separated, UTF-8 with BOM like the ``--report`` CSV, so
    Excel reads robot ids and program names with umlauts right; empty cells for unmatched results)."""
    frame = result.rows.drop(columns=["line"])
    text = frame.to_csv(index=False, na_rep="", lineterminator="\n")
    write_atomic(Path(path), ("\ufeff" + text).encode("utf-8"))
