"""The robust search runs fewer controller motions without deciding anything differently (#25
item 6): a derivative-free candidate ends as soon as its objective cannot beat what it must beat
(the objective bound), the cases run in the order the polish's Jacobian predicts they break, and
the nominal case's runs of the nominal search for seeds are reused. Each is checked here against
the search without it: the same via, energies and durations in every variant, fewer motions;
and on constructed cases for the rules' parts."""

from __future__ import annotations

import numpy as np
import pytest

from krlopt.motion.controller import ControllerMotion
from krlopt.motion.variants import motion_variants
from krlopt.optimize import executed
from krlopt.optimize.executed import ModelCase, MoveSpec, ViaSearch, optimize_executed
from krlopt.robot.description import load_robot
from krlopt.robot.dynamics import build_dynamics
from tests.thesis import END, START


@pytest.fixture(scope="module")
def cases():
    model = ControllerMotion()
    return [ModelCase(v.name, build_dynamics(v.desc), model) for v in motion_variants(load_robot(None))]


def _unscreened(monkeypatch):
    """The search as it was: no objective bound, cases in the order they last broke, the
    nominal case's runs not shared with the nominal search for seeds."""
    point = ViaSearch.point
    monkeypatch.setattr(ViaSearch, "point", lambda self, x, bound=None: point(self, x))
    monkeypatch.setattr(ViaSearch, "_case_order", lambda self: list(self.order))
    monkeypatch.setattr(ViaSearch, "nominal_runs", property(lambda self: {}))


@pytest.mark.parametrize("slack", [0.0, 0.05])
def test_screening_finds_the_same_via_with_fewer_motions(cases, monkeypatch, slack):
    """The thesis cell over the variant set; at --slack 0.05 the fine grid rejects the search's
    five best points and the sixth is taken, so the candidates a bound ended are ranked too
    (573 -> 519 and 1248 -> 1149 motions)."""
    screened = optimize_executed(cases[0].dyn, cases[0].motion, START, END, MoveSpec(), cases=cases,
                                 slack_s=slack)
    with monkeypatch.context() as m:
        _unscreened(m)
        plain = optimize_executed(cases[0].dyn, cases[0].motion, START, END, MoveSpec(), cases=cases,
                                  slack_s=slack)
    assert screened.status == plain.status == "optimized"
    assert list(screened.via_deg) == list(plain.via_deg)
    assert screened.via_vel_percent == plain.via_vel_percent
    assert screened.via_acc_percent == plain.via_acc_percent
    assert screened.variants == plain.variants
    assert screened.evaluations < plain.evaluations - 0.07 * plain.evaluations


class _Ranked:
    """What ViaSearch._ranked reads: found points, candidates a bound ended (their objective
    over the cases run in memo), and point() completing one."""

    def __init__(self, found, bounded, complete, e0=100.0):
        self.found = list(found)
        self.bounded = dict.fromkeys(bounded, 0.0)
        self.memo = {key: (lower, np.full(3, -1.0)) for key, (lower, _) in bounded.items()}
        self.complete = complete
        self.prepared = [type("C", (), {"e0": e0})()]
        self.completed = []

    def point(self, x):
        key = np.asarray(x, float).tobytes()
        self.bounded.pop(key)
        self.completed.append(key)
        self.memo[key] = self.complete[key]
        return self.memo[key]


def _key(v):
    return np.array([v], float).tobytes()


def test_ranked_gives_the_order_the_unscreened_search_would_have():
    """Found points 10, 30, 50; a bound ended two candidates whose whole objectives are 20
    (feasible) and 40 (breaks a limit in a case not run): ranked, 10, 20, 30, 50, and a
    candidate is completed only when the points before it are used up."""
    a, b, c, d, e = (_key(v) for v in (1, 2, 3, 4, 5))
    feasible, breaks = (20.0, np.zeros(3)), (40.0, np.array([0.1, -0.2, 0.3]))
    stub = _Ranked([(30.0, c), (10.0, a), (50.0, e)], {b: (15.0, None), d: (35.0, None)},
                   {b: feasible, d: breaks})
    order = executed.ViaSearch._ranked(stub)
    assert next(order) == a
    assert stub.completed == []  # the best is taken before any completion
    assert list(order) == [b, c, e]
    assert stub.completed == [b, d]


def test_ranked_drops_a_completed_candidate_that_saves_nothing():
    a, b = _key(1), _key(2)
    stub = _Ranked([(90.0, a)], {b: (80.0, None)}, {b: (100.0, np.zeros(3))}, e0=100.0)
    assert list(executed.ViaSearch._ranked(stub)) == [a]


class _Order:
    """What ViaSearch._case_order reads after the polish."""

    def __init__(self, slopes, x, order, limits_per_case):
        self.slopes, self.candidate_x, self.order, self.full = slopes, np.asarray(x, float), order, False
        self.prepared = [type("C", (), {"limits": [None] * n})() for n in limits_per_case]


def test_the_cases_predicted_to_break_run_first_then_the_one_that_sets_the_objective():
    """Three cases of two limits each; from x0 = 0 a step of +1 in x is predicted to take case 2
    to -0.3 and case 0 to -0.1 (case 1 stays at +0.5); case 1 set the objective (the largest
    energy above its original)."""
    m0 = np.array([0.2, 0.4, 0.5, 0.6, 0.1, 0.3])
    gm = np.array([[-0.3], [0.0], [0.0], [0.0], [-0.4], [0.0]])
    stub = _Order((np.zeros(1), m0, gm, [-5.0, -1.0, -9.0]), [1.0], [1, 0, 2], [2, 2, 2])
    assert executed.ViaSearch._case_order(stub) == [2, 0, 1]
    stub = _Order((np.zeros(1), m0, gm, [-5.0, -1.0, -9.0]), [0.0], [2, 0, 1], [2, 2, 2])
    # nothing predicted to break: the setter, then as they last broke
    assert executed.ViaSearch._case_order(stub) == [1, 2, 0]
    stub.slopes = None
    assert executed.ViaSearch._case_order(stub) == [2, 0, 1]  # before the polish: as last broke


@pytest.mark.parametrize("budget", [75, 80])
def test_the_polish_differences_that_end_the_budget_run_screened_with_the_same_result(cases, monkeypatch,
                                                                                     budget):
    """With these evaluation budgets the thesis move's polish ends on its differences at an
    iterate (no step is taken from them): run screened, they give the same via and variants."""
    calls = []
    last = ViaSearch._last_differences

    def counted(self, x, points):
        calls.append(last(self, x, points))
        return calls[-1]

    monkeypatch.setattr(ViaSearch, "_last_differences", counted)
    screened = optimize_executed(cases[0].dyn, cases[0].motion, START, END, MoveSpec(), cases=cases,
                                 max_evaluations=budget)
    assert any(calls)
    monkeypatch.setattr(ViaSearch, "_last_differences", lambda self, x, points: False)
    plain = optimize_executed(cases[0].dyn, cases[0].motion, START, END, MoveSpec(), cases=cases,
                              max_evaluations=budget)
    assert screened.status == plain.status == "optimized"
    assert list(screened.via_deg) == list(plain.via_deg)
    assert screened.variants == plain.variants
    assert screened.evaluations < plain.evaluations
