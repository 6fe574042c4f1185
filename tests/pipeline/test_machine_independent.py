"""#25 item 5: the search is monotone in the time budget and does not depend on the machine.

`optimize --slack 0.2` on the thesis cell said "unchanged ... on the fine grid" under
OPENBLAS_CORETYPE=Haswell and saved 23.9 % under =Sandybridge on the same CPU: every best
candidate broke A4's speed limit by 2.5e-7 of it on the fine grid, and which candidates the
search reached depended on the last bits of BLAS sums. The figures are compared here across
the budgets and across two BLAS kernels, in subprocesses (the kernel is chosen at load time)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from click.testing import CliRunner

from krlopt.cli import cli
from tests.conftest import ROOT, SAMPLES

THESIS = SAMPLES / "kleben_seitenwand"
SLACKS = (0.0, 0.05, 0.1, 0.15, 0.2, 0.3)
KERNELS = ("Haswell", "Sandybridge")


def _move(*extra) -> dict:
    result = CliRunner().invoke(cli, ["optimize", str(THESIS), "--dry-run", "--format", "json", "--jobs", "1",
                                      "--no-progress", *extra], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    (move,) = json.loads(result.stdout)["moves"]
    return move


def test_a_larger_time_budget_never_saves_less():
    # --nominal: the budget is the nominal original's (robust: each variant's own, docs/robust.md)
    moves = [_move("--slack", str(s), "--nominal") for s in SLACKS]
    savings = [m["saving_j"] if m["status"] == "optimized" else 0.0 for m in moves]
    assert all(m["status"] == "optimized" for m in moves), [m["reason"] for m in moves]
    assert all(b >= a - 1e-6 for a, b in zip(savings, savings[1:], strict=False)), savings
    for slack, move in zip(SLACKS, moves, strict=True):
        budget = max(slack, 0.02 * move["duration_before_s"])
        assert move["time_change_s"] <= budget + 1e-3, (slack, move["time_change_s"])
    assert savings[4] > savings[0] + 100.0  # 0.2 s buys a slower via: well over 100 J more


def _openblas() -> bool:
    import numpy as np

    config = np.show_config(mode="dicts")
    name = str(config.get("Build Dependencies", {}).get("blas", {}).get("name", ""))
    return "openblas" in name.lower()


FIGURES = """
import json, sys
from click.testing import CliRunner
from krlopt.cli import cli
out = {}
for slack in sys.argv[2:]:
    r = CliRunner().invoke(cli, ["optimize", sys.argv[1], "--dry-run", "--format", "json", "--jobs", "1",
                                 "--no-progress", "--slack", slack], catch_exceptions=False)
    (m,) = json.loads(r.stdout)["moves"]
    out[slack] = [m["status"], m["energy_optimized_j"], m["duration_after_s"] or m["duration_before_s"]]
print(json.dumps(out))
"""


def kernel_figures(kernel: str, slacks=("0", "0.2")) -> dict:
    """The optimiser's key figures (status, energy after, duration after) under one BLAS kernel."""
    env = dict(os.environ, OPENBLAS_CORETYPE=kernel, PYTHONPATH=str(ROOT))
    done = subprocess.run([sys.executable, "-c", FIGURES, str(THESIS), *slacks], env=env, cwd=ROOT,
                          capture_output=True, text=True, timeout=600, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(not _openblas(),
                    reason="numpy's BLAS is not OpenBLAS: OPENBLAS_CORETYPE chooses no kernel")
def test_two_blas_kernels_give_the_same_figures():
    a, b = (kernel_figures(k) for k in KERNELS)
    for slack in a:
        (sa, ea, da), (sb, eb, db) = a[slack], b[slack]
        assert sa == sb == "optimized", (slack, a, b)
        assert abs(ea - eb) <= 0.1 and abs(da - db) <= 1e-3, (slack, a, b)


def test_robust_run_reports_the_range_over_the_variants(tmp_path):
    """--variants: JSON carries [min, max] and the names, the CSV both ends, the table the range;
    the worst variant's time change is the move's, each within that variant's 2 %."""
    from tests.optimize.test_robust import NAMES

    report = tmp_path / "moves.csv"
    move = _move("--variants", ",".join(NAMES), "--report", str(report))
    assert move["status"] == "optimized" and move["variants"] == ["default", *NAMES]
    lo, hi = move["saving_pct_range"]
    assert 0 < lo <= move["saving_pct"] <= hi
    assert move["time_change_s"] == move["time_change_range_s"][1]
    assert move["energy_optimized_range_j"][0] <= move["energy_optimized_range_j"][1]
    import csv

    (row,) = csv.DictReader(report.open(encoding="utf-8-sig"))
    assert float(row["saving_pct_min"]) == pytest.approx(lo)
    assert float(row["saving_pct_max"]) == pytest.approx(hi)
    assert row["variants"] == ",".join(["default", *NAMES])
    table = CliRunner().invoke(cli, ["optimize", str(THESIS), "--dry-run", "--jobs", "1", "--no-progress",
                                     "--variants", ",".join(NAMES)]).output
    assert f"({lo:.1f}-{hi:.1f})" in table
    bad = CliRunner().invoke(cli, ["optimize", str(THESIS), "--dry-run", "--variants", "nope"])
    assert bad.exit_code == 2 and "known: default" in bad.output
