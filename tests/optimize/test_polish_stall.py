"""The SQP polish over several controller variants ends when it stalls (#25 item 6): every
candidate it runs costs one motion per variant, so iterations that no longer pay are cut. The
rule must not change what the search finds where the polish used to run its whole budget."""

from __future__ import annotations

import pytest

from krlopt.motion.controller import ControllerMotion
from krlopt.motion.variants import motion_variants
from krlopt.optimize import executed
from krlopt.optimize.executed import ModelCase, MoveSpec, _Stall, optimize_executed
from krlopt.robot.description import load_robot
from krlopt.robot.dynamics import build_dynamics
from tests.thesis import END, START


def test_a_feasible_polish_ends_after_two_iterations_that_gain_less_than_the_stall_energy():
    stall = _Stall()
    assert [stall.stalled(True, e) for e in (2426.91, 2426.75, 2426.75)] == [False, False, True]
    # one slow iteration and then progress again (slack 0.05 on the thesis cell): it goes on
    stall = _Stall()
    assert [stall.stalled(True, e) for e in (2426.75, 2414.51, 2414.51, 2380.0, 2379.9)] == [False] * 5


def test_an_infeasible_polish_is_never_stalled():
    """Before a feasible point the polish runs on: SLSQP's worst breach may stagnate for five
    iterations and then reach a via (generated plant, Cell0005 move 3: 3.98 %)."""
    stall = _Stall()
    assert not any(stall.stalled(False, 2557.95) for _ in range(8))


@pytest.fixture(scope="module")
def cases():
    model = ControllerMotion()
    return [ModelCase(v.name, build_dynamics(v.desc), model) for v in motion_variants(load_robot(None))]


def test_the_stall_rule_finds_the_via_of_the_whole_budget_with_fewer_motions(cases, monkeypatch):
    """The thesis cell over the variant set: the polish without the rule (it ran its whole
    budget) and with it reach the same via, energies and durations in every variant."""
    ruled = optimize_executed(cases[0].dyn, cases[0].motion, START, END, MoveSpec(), cases=cases)
    monkeypatch.setattr(executed, "SQP_STALL_STRIKES", 10 ** 6)
    whole = optimize_executed(cases[0].dyn, cases[0].motion, START, END, MoveSpec(), cases=cases)
    assert ruled.status == whole.status == "optimized"
    assert list(ruled.via_deg) == list(whole.via_deg)
    assert ruled.variants == whole.variants
    assert ruled.evaluations < whole.evaluations - 80  # 573 against 675 motions
