"""The shipped sample inventory is valid and names programs that exist in samples/."""

from __future__ import annotations

import subprocess
import sys

from fleet import fleet_table, read_inventory, read_savings
from fleet.compute import looks_like_path
from tests.conftest import SAMPLES

from .helpers import move, write_report

INVENTORY = SAMPLES / "fleet" / "inventory.csv"


def test_sample_inventory_reads():
    inv = read_inventory(INVENTORY)
    assert 6 <= inv["robot_id"].nunique() <= 10
    assert (inv["robots"] > 1).any()
    assert {p.casefold() for p in inv["program"]} == {"klebenseitenwand", "palettieren", "umsetzen"}


def test_sample_programs_exist_as_sample_files():
    programs = {p.stem.casefold() for p in SAMPLES.rglob("*") if p.suffix.lower() == ".src"}
    for program in read_inventory(INVENTORY)["program"]:
        assert not looks_like_path(program)
        assert program.casefold() in programs, f"{program} is not a .src in {SAMPLES}"


def test_sample_flow_through_the_console_script(tmp_path):
    """The two-command flow's second half, via the real entry point (exit codes reach the shell)."""
    report = write_report(tmp_path / "p.csv", [move("KlebenSeitenwand", 299.0), move("Umsetzen", 10.0)])
    inv = read_inventory(INVENTORY)
    expected = fleet_table(inv, read_savings(report))
    assert expected.unknown_programs == ["Palettieren"]
    run = subprocess.run([sys.executable, "-m", "krlopt", "fleet", str(INVENTORY), "--savings", str(report)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 1, run.stderr
    assert "Palettieren" in run.stderr and "Traceback" not in run.stderr
    # glue: runs/day 2x2400 + 2x2400 + 2x1200x2 robots, 299 J; Umsetzen: 2x2400 + 1x1200 + 1x2400x3, 10 J
    kwh = (299.0 * (2 * 2400 + 2 * 2400 + 2 * 1200 * 2) + 10.0 * (2 * 2400 + 1200 + 2400 * 3)) * 250 / 3.6e6
    assert abs(expected.totals["kwh_per_year"] - kwh) < 1e-9
    assert f"{kwh:,.2f}" in run.stdout
