"""kWh/EUR/CO2 per year: the thesis' fleet figure, invariants, matching rules."""

from __future__ import annotations

import math

import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fleet import fleet_table, read_inventory, read_savings
from fleet.inventory import INVENTORY_COLUMNS
from fleet.savings import SAVINGS_COLUMNS
from krlopt.errors import KrlError

from .helpers import move, write_inventory, write_report

# domain.md section 6: 299 J x 2 runs per car x 2400 cars per day x 250 days = 99.7 kWh per year.
THESIS_KWH = 99.67
THESIS_KWH_AT_90_PCT = 110.74


def _thesis_files(tmp_path):
    inv = write_inventory(tmp_path / "inv.csv", [["ZB1-110R1", "KlebenSeitenwand", "2", "2400", "250", "1"]])
    rep = write_report(tmp_path / "p.csv", [move("KlebenSeitenwand", 299.0)])
    return read_inventory(inv), read_savings(rep)


def test_thesis_fleet_figure(tmp_path):
    inv, sav = _thesis_files(tmp_path)
    result = fleet_table(inv, sav, price=0.2, co2=0.4)
    row = result.rows.iloc[0]
    assert row["matched"] and row["saving_j_per_run"] == 299.0
    assert row["kwh_per_year"] == pytest.approx(THESIS_KWH, abs=0.005)
    assert row["eur_per_year"] == pytest.approx(THESIS_KWH * 0.2, abs=0.002)
    assert row["co2_kg_per_year"] == pytest.approx(THESIS_KWH * 0.4, abs=0.002)
    assert result.totals["kwh_per_year"] == pytest.approx(THESIS_KWH, abs=0.005)
    assert result.warnings == [] and result.unknown_programs == []


def test_thesis_fleet_figure_at_90_percent(tmp_path):
    inv, sav = _thesis_files(tmp_path)
    result = fleet_table(inv, sav, efficiency=0.9)
    assert result.totals["kwh_per_year"] == pytest.approx(THESIS_KWH_AT_90_PCT, abs=0.005)


@pytest.mark.parametrize("efficiency", [0.0, -0.5, 1.01, math.nan])
def test_efficiency_must_be_in_zero_one(tmp_path, efficiency):
    inv, sav = _thesis_files(tmp_path)
    with pytest.raises(KrlError):
        fleet_table(inv, sav, efficiency=efficiency)


def test_unknown_programs_are_marked_not_zero(tmp_path):
    inv = read_inventory(write_inventory(tmp_path / "inv.csv", [
        ["R1", "KlebenSeitenwand", "2", "2400", "250", "1"],
        ["R2", "Schweissen", "1", "2400", "250", "1"],
        ["R3", "Schweissen", "1", "2400", "250", "2"],
        ["R4", "kleben-seitenwand", "1", "1", "1", "1"],
    ]))
    sav = read_savings(write_report(tmp_path / "p.csv", [move("KlebenSeitenwand", 299.0)]))
    result = fleet_table(inv, sav)
    assert list(result.rows["matched"]) == [True, False, False, False]
    assert result.rows["kwh_per_year"][1:].isna().all()
    assert result.unknown_programs == ["Schweissen", "kleben-seitenwand"]
    assert len(result.warnings) == 3
    assert result.warnings[0].startswith(f"{tmp_path / 'inv.csv'}:3: program Schweissen of robot R2")
    assert result.totals["kwh_per_year"] == pytest.approx(THESIS_KWH, abs=0.005)


def test_known_program_without_optimized_moves_saves_zero(tmp_path):
    inv = read_inventory(write_inventory(tmp_path / "inv.csv", [["R1", "umsetzen", "1", "100", "250", "1"]]))
    sav = read_savings(write_report(tmp_path / "p.csv", [move("Umsetzen", None, status="skipped"),
                                                         move("Umsetzen", None, status="failed", line=20)]))
    result = fleet_table(inv, sav)
    assert bool(result.rows.loc[0, "matched"]) and result.rows.loc[0, "kwh_per_year"] == 0.0
    assert result.rows.loc[0, "note"] == "1 of 2 moves failed in the report"
    assert result.unknown_programs == []


def test_program_given_as_path_matches_report_file(tmp_path):
    inv = read_inventory(write_inventory(tmp_path / "inv.csv", [
        ["R1", r"KRC\R1\Program\cell1\Palettieren.src", "1", "3600", "1", "1"],
        ["R2", "cell2/Palettieren", "1", "3600", "1", "1"],
        ["R3", "Palettieren", "1", "3600", "1", "1"],  # name alone: ambiguous between two cells
    ]))
    sav = read_savings(write_report(tmp_path / "p.csv", [
        move("Palettieren", 1000.0, file="cell1/Palettieren.src"),
        move("Palettieren", 2000.0, file="cell2/Palettieren.src"),
    ]))
    result = fleet_table(inv, sav)
    assert list(result.rows["kwh_per_year"][:2]) == pytest.approx([1.0, 2.0])  # 3600 runs x J / 3.6e6
    assert not result.rows.loc[2, "matched"] and "ambiguous" in result.rows.loc[2, "note"]


def test_empty_report_matches_nothing(tmp_path):
    inv, _ = _thesis_files(tmp_path)
    sav = read_savings(write_report(tmp_path / "empty.csv", []))
    result = fleet_table(inv, sav)
    assert result.matched_count == 0 and result.unknown_programs == ["KlebenSeitenwand"]


finite = st.floats(min_value=0, max_value=1e4, allow_nan=False)


@settings(max_examples=40, deadline=None)
@given(rows=st.lists(st.tuples(finite, finite, finite, st.floats(0, 366), st.integers(1, 20)),
                     min_size=1, max_size=8),
       efficiency=st.floats(min_value=0.05, max_value=1.0), price=finite, co2=finite)
def test_against_a_plain_python_sum(rows, efficiency, price, co2):
    """A second implementation: plain float arithmetic over the rows gives the same figures."""
    n = len(rows)
    inv = pd.DataFrame({"robot_id": [f"R{i}" for i in range(n)], "program": [f"P{i}" for i in range(n)],
                        "runs_per_unit": [r[1] for r in rows], "units_per_day": [r[2] for r in rows],
                        "days_per_year": [r[3] for r in rows], "robots": [r[4] for r in rows],
                        "line": list(range(2, n + 2))}, columns=INVENTORY_COLUMNS)
    sav = pd.DataFrame({"program": [f"P{i}" for i in range(n)], "file": [f"p{i}.src" for i in range(n)],
                        "moves": 1, "optimized_moves": 1, "failed_moves": 0,
                        "saving_j_per_run": [r[0] for r in rows], "line": 2}, columns=SAVINGS_COLUMNS)
    result = fleet_table(inv, sav, price=price, co2=co2, efficiency=efficiency)
    expected = [s * r * u * d * k / 3.6e6 / efficiency for s, r, u, d, k in rows]
    assert list(result.rows["kwh_per_year"]) == pytest.approx(expected, rel=1e-12, abs=1e-12)
    assert result.totals["kwh_per_year"] == pytest.approx(sum(expected), rel=1e-12, abs=1e-12)
    assert result.totals["eur_per_year"] == pytest.approx(sum(expected) * price, rel=1e-12, abs=1e-9)
    assert result.totals["co2_kg_per_year"] == pytest.approx(sum(expected) * co2, rel=1e-12, abs=1e-9)
    # n identical robots in one row save as much as n rows of one robot each
    doubled = fleet_table(inv.assign(robots=inv["robots"] * 2), sav, price=price, co2=co2,
                          efficiency=efficiency)
    assert doubled.totals["kwh_per_year"] == pytest.approx(2 * result.totals["kwh_per_year"], rel=1e-12)


def test_robust_moves_sum_their_worst_and_best_variant(tmp_path):
    """#25 item 4: a robust report's moves carry the saving's range over the controller
    variants; the fleet sums the worst and the best case beside the nominal figure."""
    inv = write_inventory(tmp_path / "inv.csv", [["ZB1-110R1", "KlebenSeitenwand", "2", "2400", "250", "1"]])
    a, b = move("KlebenSeitenwand", 299.0, line=10), move("KlebenSeitenwand", 100.0, line=20)
    a.saving_range_j, b.saving_range_j = [200.0, 350.0], [50.0, 120.0]
    plain = move("KlebenSeitenwand", 10.0, line=30)  # a nominal move: its range is its saving
    result = fleet_table(read_inventory(inv), read_savings(write_report(tmp_path / "p.csv", [a, b, plain])))
    row = result.rows.iloc[0]
    per_j = THESIS_KWH / 299.0  # kWh per year for one J per run
    assert row["kwh_per_year"] == pytest.approx(409.0 * per_j, rel=1e-4)
    assert row["kwh_per_year_min"] == pytest.approx(260.0 * per_j, rel=1e-4)
    assert row["kwh_per_year_max"] == pytest.approx(480.0 * per_j, rel=1e-4)
    assert result.totals["kwh_per_year_min"] == pytest.approx(260.0 * per_j, rel=1e-4)
