"""Move and file records -> the potential CSV, the JSON document and a terminal table."""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence

from ..results import REPORT_COLUMNS, FileResult, MoveResult


def report_csv(moves: Sequence[MoveResult]) -> bytes:
    """The ``--report`` CSV: one row per move, the columns of cli.md (UTF-8 with BOM for Excel)."""
    buffer = io.StringIO(newline="")
    writer = csv.DictWriter(buffer, fieldnames=REPORT_COLUMNS, lineterminator="\r\n")
    writer.writeheader()
    for move in moves:
        writer.writerow({k: "" if v is None else v for k, v in move.to_row().items()})
    return ("\ufeff" + buffer.getvalue()).encode("utf-8")


def ranked(moves: Sequence[MoveResult]) -> list[MoveResult]:
    """Moves by saving, largest first (moves without a saving last, in input order)."""
    return sorted(moves, key=lambda m: -(m.saving_j or 0.0) if m.status == "optimized" else 0.0)


def batch_document(moves: Sequence[MoveResult], files: Sequence[FileResult], summary: dict) -> dict:
    """The ``--format json`` document: ``{"moves": [...], "files": [...], "summary": {...}}``."""
    return {
        "moves": [m.to_dict() for m in moves],
        "files": [f.to_dict() for f in files],
        "errors": [f.error for f in files if f.error],
        "summary": summary,
    }


def _fmt(value, digits=1) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        text = f"{value:.{digits}f}"
        return text[1:] if text.startswith("-") and float(text) == 0 else text  # no "-0.0"
    return str(value)


LEFT = {"program", "point", "status", "closest", "robot"}  # text columns of the table


def _signed(value) -> str:
    """A time change with its sign (+0.012); '-' when unknown."""
    if value is None:
        return "-"
    text = f"{value:+.3f}"
    return "+0.000" if float(text) == 0 else text


def _saving_pct(m: MoveResult) -> str:
    """The saving %, with its range over the controller variants when there is one: 12.3 (9.8-14.1)."""
    if m.saving_pct_range is None or m.status != "optimized":
        return _fmt(m.saving_pct)
    lo, hi = m.saving_pct_range
    return f"{_fmt(m.saving_pct)} ({_fmt(lo)}-{_fmt(hi)})"


def moves_table(moves: Sequence[MoveResult]) -> str:
    """A fixed-width table of the moves for the terminal (with a cell: clearance and obstacle)."""
    cell = any(m.min_clearance_mm is not None for m in moves)
    header = ["program", "line", "point", "status", "E before [J]", "E after [J]", "saving [J]",
              "saving %", "t before [s]", "t change [s]", "TCP dev [mm]"] \
        + (["clearance [mm]", "closest"] if cell else []) + ["reason"]
    rows = [
        [m.program, str(m.line), m.point or "-", m.status, _fmt(m.energy_initial_j),
         _fmt(m.energy_optimized_j), _fmt(m.saving_j), _saving_pct(m), _fmt(m.duration_before_s, 3),
         _signed(m.time_change_s), _fmt(m.max_tcp_deviation_mm, 0)]
        + ([_fmt(m.min_clearance_mm, 0), m.closest_obstacle or "-"] if cell else []) + [m.reason or ""]
        for m in moves
    ]
    if any(m.robot and "(" in m.robot for m in moves):  # values from a backup: say which
        header.insert(-1, "robot")
        for row, m in zip(rows, moves, strict=True):
            row.insert(-1, m.robot or "-")
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header) - 1)]
    lines = []
    for row in [header, *rows]:
        pairs = enumerate(zip(row[:-1], widths, strict=True))
        cells = [c.ljust(w) if header[i] in LEFT else c.rjust(w) for i, (c, w) in pairs]
        lines.append("  ".join(cells + [row[-1]]).rstrip())
    return "\n".join(lines)


def summary_of(moves: Sequence[MoveResult], files: Sequence[FileResult]) -> dict:
    """Counts and totals for the last lines of a run."""
    by_status = {s: sum(1 for m in moves if m.status == s) for s in ("optimized", "unchanged",
                                                                      "skipped", "failed")}
    saving = sum(m.saving_j or 0.0 for m in moves if m.status == "optimized")
    before = sum(m.energy_initial_j or 0.0 for m in moves if m.status == "optimized")
    return {
        "moves": len(moves),
        **by_status,
        "files": len(files),
        "files_failed": sum(1 for f in files if f.status == "failed"),
        "files_written": sum(1 for f in files if f.status == "written"),
        "saving_j": round(saving, 3),
        "saving_pct": round(100 * saving / before, 3) if before else 0.0,
    }
