"""#25 item 4: `krlopt simulate` gives each controller variant's duration (to standstill and
power-timed as the thesis timed it) and energy, and their ranges. The thesis' via program (its
adjusted point, C_DIS 500) was measured about 0.2 s longer than the original (1.20 s, timed at
the power threshold): the variants' range of the via program must contain that."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from krlopt.cli import cli

START = "{A1 -53.8,A2 -70.34,A3 98.82,A4 -69.87,A5 -58.7,A6 55.7}"
END = "{A1 -7.61,A2 -119.27,A3 88.49,A4 10.27,A5 32.41,A6 -10.19}"
# the thesis optimum with A4-A6 at their mean with the midpoint (eq. 5.13), as measured
ADJUSTED = "{A1 -25.0007,A2 -96.0711,A3 98.82,A4 -9.765,A5 -30.4636,A6 6.2825}"
MEASURED_ORIGINAL_S, MEASURED_VIA_EXTRA_S = 1.20, 0.2


def _simulate(*args) -> dict:
    result = CliRunner().invoke(cli, ["simulate", "--start", START, "--end", END, "--format", "json", *args])
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


@pytest.fixture(scope="module")
def runs():
    return _simulate("--no-via"), _simulate("--via", ADJUSTED, "--cdis", "500")


def test_each_variant_and_the_ranges(runs):
    original, _ = runs
    rows = original["variants"]
    assert rows[0]["name"] == "default" and len(rows) > 1
    assert rows[0]["duration_s"] == pytest.approx(original["duration_s"])
    assert rows[0]["energy_j"] == pytest.approx(original["energy_j"])
    pairs = (("duration_s", "duration_range_s"), ("duration_power_timed_s", "duration_power_timed_range_s"),
             ("energy_j", "energy_range_j"))
    for key, field in pairs:
        values = [r[key] for r in rows]
        assert original[field] == [min(values), max(values)]
    # every variant is calibrated on the measured original (power-timed 1.20 s +- 0.03 s)
    lo, hi = original["duration_power_timed_range_s"]
    assert MEASURED_ORIGINAL_S - 0.03 <= lo <= hi <= MEASURED_ORIGINAL_S + 0.03


def test_the_via_program_range_contains_the_measured_time(runs):
    original, via = runs
    extra = [v["duration_power_timed_s"] - o["duration_power_timed_s"]
             for v, o in zip(via["variants"], original["variants"], strict=True)]
    # the max is wrist_capped's +0.200 s (planning_accelerations is no member of the set any more):
    # allow one 4 ms sample of the power timing, as tests/motion/test_variants.py does
    assert min(extra) < MEASURED_VIA_EXTRA_S <= max(extra) + 0.004, extra
    lo, hi = via["duration_power_timed_range_s"]
    assert lo <= MEASURED_ORIGINAL_S + MEASURED_VIA_EXTRA_S <= hi + 0.004


def test_acc_beside_vel_slows_every_variant(runs):
    """--acc PCT: the move at ACC 30 % takes longer than at 100 % in each variant, and
    ACC 100 % is the run without the flag."""
    original, _ = runs
    slow = _simulate("--no-via", "--acc", "30")
    same = _simulate("--no-via", "--acc", "100")
    assert same["duration_s"] == original["duration_s"] and same["energy_j"] == original["energy_j"]
    for a, b in zip(slow["variants"], original["variants"], strict=True):
        assert a["duration_s"] > b["duration_s"] + 0.05, (a, b)
