"""Robust optimisation over controller variants (#25 item 2): a via point is taken only if it
keeps, in every variant, the time budget of that variant's own original and every limit, and
saves energy there. Checked here by re-running the result in each variant independently."""

from __future__ import annotations

import numpy as np
import pytest

from krlopt.motion.controller import ControllerMotion
from krlopt.motion.variants import motion_variants
from krlopt.optimize.evaluate import evaluate, motion_energy
from krlopt.optimize.executed import ModelCase, MoveSpec, optimize_executed, time_budget
from krlopt.optimize.limits import first_breach, standard_limits
from krlopt.robot.description import load_robot
from krlopt.robot.dynamics import build_dynamics
from tests.thesis import END, START

# the set the CLI finds a robust via for on the thesis cell (docs/robust.md: 12.9 %, 8.4-16.7)
NAMES = ("wrist_capped", "replan", "first_order", "friction_plus_25", "recorded_vel_acc", "friction_minus_25")


@pytest.fixture(scope="module")
def robust():
    variants = motion_variants(load_robot(None), NAMES)
    model = ControllerMotion()
    cases = [ModelCase(v.name, build_dynamics(v.desc), model) for v in variants]
    res = optimize_executed(cases[0].dyn, model, START, END, MoveSpec(), cases=cases)
    return variants, cases, res


def test_the_robust_via_holds_and_saves_in_every_variant(robust):
    variants, cases, res = robust
    assert res.status == "optimized"
    assert [v["name"] for v in res.variants] == ["default", *NAMES]
    spec, model = MoveSpec(), ControllerMotion()
    for v, case, reported in zip(variants, cases, res.variants, strict=True):
        before = evaluate(case.dyn, model.run(case.dyn, START, spec.original(END)))
        after = evaluate(case.dyn, model.run(case.dyn, START, spec.rewritten(res.via_deg, END)))
        assert after.motion.duration_s <= time_budget(before.motion.duration_s) + 1e-6, v.name
        assert first_breach(after, standard_limits(v.desc)) is None, v.name
        assert motion_energy(after, "dc-bus") < motion_energy(before, "dc-bus"), v.name
        assert reported["energy_optimized_j"] == pytest.approx(motion_energy(after, "dc-bus"), rel=1e-9)
        assert reported["duration_after_s"] == pytest.approx(after.motion.duration_s, abs=1e-9)


def test_the_nominal_optimum_breaks_the_wrist_capped_budget(robust):
    """Why robust: the nominal via (17.7 % at +0.029 s) takes +0.42 s in the wrist-capped variant."""
    variants, cases, _ = robust
    nominal = optimize_executed(cases[0].dyn, ControllerMotion(), START, END, MoveSpec())
    case = cases[[v.name for v in variants].index("wrist_capped")]
    spec, model = MoveSpec(), ControllerMotion()
    before = model.run(case.dyn, START, spec.original(END))
    after = model.run(case.dyn, START, spec.rewritten(nominal.via_deg, END))
    assert after.duration_s - before.duration_s > 0.3
    assert np.isfinite(nominal.energy_optimized_j)
