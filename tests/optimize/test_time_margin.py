"""A calibrated description's duration residual is taken off every move's time allowance: the
optimiser does not trust a forecast closer to the budget than the model met its own recording."""

from __future__ import annotations

import json
import tomllib

import pytest
from click.testing import CliRunner

from krlopt.cli import cli
from krlopt.optimize.executed import time_budget
from krlopt.robot.description import load_robot
from krlopt.robot.overlay import duration_residual_s
from tests.conftest import SAMPLES

OVERLAY = SAMPLES / "traces" / "calibration" / "synthetic_robot.toml"


def test_the_residual_is_the_largest_duration_miss_of_the_overlays_runs():
    runs = tomllib.loads(OVERLAY.read_text(encoding="utf-8"))["overlay"]["residual"]
    misses = [abs(r["duration_model_s"] - r["duration_measured_s"]) for r in runs]
    assert len(misses) >= 3 and max(misses) > 0
    assert duration_residual_s(load_robot(OVERLAY)) == pytest.approx(max(misses), abs=1e-12)


def test_a_description_that_is_not_a_calibration_has_no_margin():
    assert duration_residual_s(load_robot("kr210-r2700-2")) == 0.0


def test_the_margin_comes_off_the_allowance_and_never_below_the_original():
    assert time_budget(1.0, 0.02, 0.0, 0.005) == pytest.approx(1.015)
    assert time_budget(1.0, 0.02, 0.1, 0.005) == pytest.approx(1.095)  # off the slack when it rules
    assert time_budget(1.0, 0.02, 0.0, 0.05) == 1.0  # a margin above the allowance: no time at all
    assert time_budget(1.0, 0.02) == pytest.approx(1.02)


def test_optimize_with_a_calibration_keeps_its_forecast_inside_the_budget_less_the_margin():
    margin = duration_residual_s(load_robot(OVERLAY))
    result = CliRunner().invoke(cli, ["optimize", str(SAMPLES / "kleben_seitenwand"), "--robot", str(OVERLAY),
                                      "--dry-run", "--format", "json"])
    assert result.exit_code == 0, result.output
    move = json.loads(result.output)["moves"][0]
    assert move["status"] == "optimized"
    assert move["time_change_s"] <= 0.02 * move["duration_before_s"] - margin + 1e-3  # report rounding
    assert any(n.startswith(f"time budget less {margin:.4f} s") for n in move["notes"])


def test_the_review_tradeoff_takes_the_margin_too():
    """The review page's energy/time curve is searched as optimize searches: with a calibration,
    its 2 % point stays the margin inside the budget (the duration re-measured on the original).
    It also runs at all: `krlopt review --robot OVERLAY` raised "the original evaluation handed to
    the optimiser is not the move start -> end", since behind the calibrated lag filter a run
    ends within the standstill tolerance (0.01 deg), not on the target."""
    from krlopt.motion.controller import ControllerMotion
    from krlopt.optimize.executed import MoveSpec
    from krlopt.optimize.tradeoff import tradeoff
    from krlopt.robot.dynamics import build_dynamics
    from tests.thesis import END, START

    desc = load_robot(OVERLAY)
    dyn, model = build_dynamics(desc), ControllerMotion.from_description(desc)
    margin = duration_residual_s(desc)
    d0 = model.run(dyn, START, MoveSpec().original(END)).duration_s
    (point,) = tradeoff(dyn, model, START, END, [0.0])
    assert point.status == "optimized"
    assert point.duration_s <= time_budget(d0, 0.02, 0.0, margin) + 1e-6
