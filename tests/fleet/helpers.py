"""Small inventory and report CSVs written into a test's tmp_path."""

from __future__ import annotations

import csv
from pathlib import Path

from krlopt.results import REPORT_COLUMNS, MoveResult

INVENTORY_HEADER = ["robot_id", "program", "runs_per_unit", "units_per_day", "days_per_year", "robots"]


def write_inventory(path: Path, rows, header=INVENTORY_HEADER, sep=",", encoding="utf-8") -> Path:
    with open(path, "w", newline="", encoding=encoding) as f:
        writer = csv.writer(f, delimiter=sep)
        writer.writerow(header)
        writer.writerows(rows)
    return path


def move(program: str, saving_j: float | None, status: str = "optimized", file: str | None = None,
         line: int = 10) -> MoveResult:
    return MoveResult(program=program, file=file or f"{program.lower()}/{program}.src", line=line,
                      point="XP1", status=status, saving_j=saving_j, duration_s=1.2,
                      energy_initial_j=None if saving_j is None else 2000.0 + saving_j,
                      energy_optimized_j=None if saving_j is None else 2000.0)


def write_report(path: Path, moves, extra: dict | None = None) -> Path:
    """A report as `krlopt optimize --report` writes it: REPORT_COLUMNS (+ ``extra`` columns)."""
    extra = extra or {}
    with open(path, "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=REPORT_COLUMNS + list(extra))
        writer.writeheader()
        for m in moves:
            writer.writerow({**m.to_row(), **extra})
    return path
