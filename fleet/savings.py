"""Energy saved per program run, from a krlopt report CSV (``krlopt optimize --report``).

The report has one row per move with :data:`krlopt.results.REPORT_COLUMNS`; only ``program``,
``file``, ``status`` and ``saving_j`` are used (unknown columns such as ``dry_run`` are
ignored). A program's saving per run is the sum of ``saving_j`` over its ``optimized`` moves;
a program whose moves are all unchanged, skipped or failed is known and saves 0 J. For the
yearly grid energy (``fleet.grid``) the optional ``duration_s``, ``energy_initial_j`` and
``energy_model`` give the program's cycle: ``cycle_s`` (its moves' durations) and
``energy_j_per_run`` (their energies before optimisation, in ``energy_model``). The
``robot`` column, when it carries a backup's ``$ROBNAME``, gives ``robot_id``.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from krlopt.backup.identify import robot_id_of
from krlopt.results import STATUSES

from .table_io import read_table

REQUIRED = ("program", "file", "status", "saving_j")
SAVINGS_COLUMNS = ["program", "file", "moves", "optimized_moves", "failed_moves", "saving_j_per_run",
                   "saving_min_j_per_run", "saving_max_j_per_run", "cycle_s", "energy_j_per_run",
                   "energy_model", "line", "robot_id"]


def read_savings(path: Path | str) -> pd.DataFrame:
    """Read a report CSV and sum it per program file.

    Returns one row per distinct (program, file without .src/.dat; ``file`` is its first row's)
    with :data:`SAVINGS_COLUMNS`: ``moves`` (rows in the report), ``optimized_moves``,
    ``failed_moves``, ``saving_j_per_run`` (J, sum over the optimized moves) and ``line``, the
    line of its first move (header = line 1);
    ``attrs["path"]`` holds the path. A report with a header and no moves gives an empty frame.
    Raises :class:`krlopt.errors.KrlDataError` naming file and line for a missing column, an
    unknown status, or an optimized move whose ``saving_j`` is empty, non-numeric or negative.
    """
    table = read_table(path)
    table.require(REQUIRED)
    records = []
    for i, row in enumerate(table.rows):
        line = table.lines[i]
        status = row["status"].lower()
        if status not in STATUSES:
            raise table.error(f"status {row['status']!r} is not one of {', '.join(STATUSES)}", line)
        program = row["program"] or Path(row["file"].replace("\\", "/")).stem
        if not program:
            raise table.error("program and file are both empty", line)
        saving = low = high = 0.0
        if status == "optimized":
            saving = table.number(i, "saving_j")
            if saving < 0:
                raise table.error(f"saving_j {row['saving_j']!r} of an optimized move is negative", line)
            # robust runs: the worst and best saving over the controller variants (else the saving)
            low = table.number(i, "saving_min_j", default=saving) if row.get("saving_min_j") else saving
            high = table.number(i, "saving_max_j", default=saving) if row.get("saving_max_j") else saving
        nan = float("nan")
        energy = table.number(i, "energy_initial_j", default=nan)  # the cycle: moves with an energy
        records.append({"program": program, "file": row["file"], "status": status, "saving_j": saving,
                        "saving_min_j": low, "saving_max_j": high,
                        "duration_s": table.number(i, "duration_s", default=nan) if energy == energy else nan,
                        "energy_j": energy,
                        "energy_model": row.get("energy_model", "") or "", "line": line,
                        "robot_id": robot_id_of(row.get("robot")) or ""})
    columns = ["program", "file", "status", "saving_j", "saving_min_j", "saving_max_j", "duration_s",
               "energy_j", "energy_model", "line", "robot_id"]
    moves = pd.DataFrame.from_records(records, columns=columns)
    moves["key"] = moves["program"].str.casefold()
    # a program is its .src and .dat: a failed-file row naming the .dat (it could not be written)
    # belongs to the program of the .src's move rows, not to a second program of the same name
    moves["program_file"] = moves["file"].str.replace(r"\.(src|dat)$", "", case=False, regex=True)
    moves["optimized"] = (moves["status"] == "optimized").astype(int)
    moves["failed"] = (moves["status"] == "failed").astype(int)
    grouped = moves.groupby(["key", "program_file"], sort=False)
    frame = pd.DataFrame({
        "program": grouped["program"].first(),
        "file": grouped["file"].first(),
        "moves": grouped.size(),
        "optimized_moves": grouped["optimized"].sum(),
        "failed_moves": grouped["failed"].sum(),
        "saving_j_per_run": grouped["saving_j"].sum(),
        "saving_min_j_per_run": grouped["saving_min_j"].sum(),  # the worst variant of each move
        "saving_max_j_per_run": grouped["saving_max_j"].sum(),
        "cycle_s": grouped["duration_s"].sum(min_count=1),
        "energy_j_per_run": grouped["energy_j"].sum(min_count=1),
        "energy_model": grouped["energy_model"].agg(lambda s: ",".join(sorted(set(s) - {""}))),
        "line": grouped["line"].min(),
        "robot_id": grouped["robot_id"].first(),  # the backup's $ROBNAME (krlopt's robot column)
    }).reset_index()
    frame = frame[SAVINGS_COLUMNS].astype({"moves": int, "optimized_moves": int, "failed_moves": int,
                                           "saving_j_per_run": float, "saving_min_j_per_run": float,
                                           "saving_max_j_per_run": float, "cycle_s": float,
                                           "energy_j_per_run": float, "line": int})
    frame.attrs["path"] = str(table.path)
    return frame
