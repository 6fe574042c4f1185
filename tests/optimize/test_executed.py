"""The optimiser on a motion model: limits as objects, the time budget, the derivative-free search.

Results are checked independently: the program is re-run by the motion model and its speeds,
torques, duration and energy computed here from the samples (not taken from the optimiser).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from krlopt.motion.base import PolynomialMotion, SampledMotion
from krlopt.motion.energy import energy
from krlopt.optimize.evaluate import evaluate
from krlopt.optimize.executed import MoveSpec, optimize_executed, time_budget, via_box
from krlopt.optimize.limits import (
    ROUNDING,
    MotionEvaluation,
    SpeedLimit,
    TimeBudget,
    TorqueLimit,
    first_breach,
    standard_limits,
)
from krlopt.optimize.move import optimize_move
from krlopt.optimize.tradeoff import parse_slacks, tradeoff
from krlopt.robot.dynamics import build_dynamics
from tests.thesis import END, START

from .blendmotion import BlendMotion

DEG = np.pi / 180


@pytest.fixture(scope="module")
def dyn():
    return build_dynamics()


def _independent(dyn, model, segments):
    """Duration, peak |qd| / limit, peak |tau| / limit and dc-bus energy, computed here."""
    m = model.run(dyn, START, segments)
    qd = m.qd * DEG
    tau = np.asarray(dyn.torques(m.q * DEG, qd, m.qdd * DEG))
    e = float(np.maximum((tau * qd).sum(axis=1), 0).sum() * m.energy_dt_s)
    return m.duration_s, float((np.abs(m.qd) / m.speed_limit_deg_s).max()), \
        float((np.abs(tau) / dyn.desc.torque_nm).max()), e


def _motion(qd, limit, duration=1.0):
    n = len(qd)
    t = np.linspace(0, duration, n)
    z = np.zeros((n, 6))
    return SampledMotion("test", t, z, np.asarray(qd, float), z, duration, t[1], duration / n,
                         np.zeros(n, int), np.broadcast_to(limit, (n, 6)))


def test_speed_limit_names_axis_time_and_excess():
    qd = np.zeros((5, 6))
    qd[3, 2] = 112.0 + 5.0
    ev = MotionEvaluation(_motion(qd, np.full(6, 112.0)), np.zeros((5, 6)), np.zeros((5, 6)))
    limit = SpeedLimit()
    assert limit.margin(ev).min() == pytest.approx(-5.0 / 112.0 + ROUNDING)
    why = first_breach(ev, [limit])
    assert "speed limit of A3 by 5 deg/s at t = 0.750 s" in why
    qd[3, 2] = 112.0  # exactly at the limit, as the controller runs: holds
    assert first_breach(MotionEvaluation(_motion(qd, np.full(6, 112.0)), qd * 0, qd * 0), [limit]) is None


def test_time_budget_and_its_default():
    ev = MotionEvaluation(_motion(np.zeros((3, 6)), np.ones(6), duration=1.25), np.zeros((3, 6)),
                          np.zeros((3, 6)))
    assert TimeBudget(1.25).breach(ev) is None
    assert "0.050 s beyond its time budget" in TimeBudget(1.2).breach(ev)
    assert time_budget(1.2) == pytest.approx(1.224)  # 2 % of the thesis move: 0.024 s
    assert time_budget(1.2, slack_s=0.2) == pytest.approx(1.4)  # slack replaces the tolerance
    assert time_budget(1.2, slack_s=0.01) == pytest.approx(1.224)


def test_blend_model_with_slack_saves_within_its_budget(dyn):
    model, spec = BlendMotion(), MoveSpec()
    d0, _, _, e0 = _independent(dyn, model, spec.original(END))
    res = optimize_executed(dyn, model, START, END, spec, slack_s=0.2)
    assert res.status == "optimized"
    d, speed, torque, e = _independent(dyn, model, spec.rewritten(res.via_deg, END, res.via_vel_percent,
                                                                  res.via_acc_percent))
    assert res.energy_initial_j == pytest.approx(e0) and res.energy_optimized_j == pytest.approx(e)
    assert e < e0
    assert d <= d0 + 0.2 + 1e-6 and res.duration_after_s == pytest.approx(d)
    assert speed <= 1 + 1e-6 and torque <= 1


# in the blend model with the 2 % budget, a via found by random sampling of the via box (seed 1,
# 300 draws, fine grid): it blends early enough to gain time and saves 6.4 % (2681.3 J)
BLEND_FEASIBLE_X = np.array([0.82, 0.24, 0.8, 0.64, 0.8, 0.4])


def test_without_slack_the_result_is_the_program_it_reports_and_keeps_the_budget(dyn):
    """Whatever the search finds without slack, the program it reports (the original when not
    optimised, else via and PDAT) re-run here has the reported duration and energy, and keeps
    the 2 % budget and the limits."""
    model, spec = BlendMotion(), MoveSpec()
    d0, _, _, e0 = _independent(dyn, model, spec.original(END))
    res = optimize_executed(dyn, model, START, END, spec)
    program = spec.original(END) if res.status != "optimized" else \
        spec.rewritten(res.via_deg, END, res.via_vel_percent, res.via_acc_percent)
    d, speed, torque, e = _independent(dyn, model, program)
    assert res.duration_before_s == pytest.approx(d0) and res.energy_initial_j == pytest.approx(e0)
    assert res.duration_after_s == pytest.approx(d) and res.energy_optimized_j == pytest.approx(e)
    assert d <= time_budget(d0) + 1e-6 and speed <= 1 + 1e-6 and torque <= 1
    assert e <= e0


def test_without_slack_a_seeded_feasible_via_is_kept_and_improved(dyn):
    """A feasible via handed in as a seed (found here by sampling): the result saves at least
    as much as the seed does, re-run here, within the 2 % budget."""
    model, spec = BlendMotion(), MoveSpec()
    d0, _, _, e0 = _independent(dyn, model, spec.original(END))
    _, lower, upper = via_box(dyn.desc, START, END)
    seed = lower + BLEND_FEASIBLE_X * (upper - lower)
    d_seed, _, _, e_seed = _independent(dyn, model, spec.rewritten(seed, END))
    assert d_seed <= time_budget(d0) and e_seed < 0.95 * e0  # the seed is what the comment says
    res = optimize_executed(dyn, model, START, END, spec, seeds=[(seed, 100.0, 100.0)])
    assert res.status == "optimized"
    d, speed, torque, e = _independent(dyn, model, spec.rewritten(res.via_deg, END))
    assert e <= e_seed + 1e-6 and res.energy_optimized_j == pytest.approx(e)
    assert d <= time_budget(d0) + 1e-6 and speed <= 1 + 1e-6 and torque <= 1


class _Unplannable:
    """A motion model that cannot plan any via (PlanningError), or that has a bug (another error)."""

    def __init__(self, error):
        self.inner, self.error, self.name = BlendMotion(), error, "broken"

    def run(self, dyn, start_deg, segments, tool=None, step=0.004):
        if len(segments) > 1:
            raise self.error
        return self.inner.run(dyn, start_deg, segments, tool=tool, step=step)


def test_a_motion_that_cannot_plan_is_no_candidate_but_a_bug_surfaces(dyn):
    from krlopt.motion.base import PlanningError

    res = optimize_executed(dyn, _Unplannable(PlanningError("no profile")), START, END, MoveSpec())
    assert res.status == "no-improvement" and res.energy_optimized_j == res.energy_initial_j
    with pytest.raises(ZeroDivisionError):  # it read as "no improvement" before
        optimize_executed(dyn, _Unplannable(ZeroDivisionError("a bug")), START, END, MoveSpec())


@dataclass(frozen=True)
class OneSide:
    """A limit of the kind a cell adds: in the (A1, A2) plane the path stays on one side
    (``sign``) of the straight line from start to end (the original PTP path lies on it)."""

    sign: float
    name: str = "one side"

    def side(self, ev):
        d = (END - START)[:2]
        r = ev.motion.q[:, :2] - START[:2]
        return self.sign * (r[:, 0] * d[1] - r[:, 1] * d[0]) / np.linalg.norm(d)  # [deg]

    def margin(self, ev):
        return -self.side(ev) / 10.0 + 1e-9

    def breach(self, ev):
        worst = self.side(ev).max()
        return None if worst <= 1e-9 else f"leaves its side by {worst:.3f} deg"


@pytest.mark.parametrize("model", [PolynomialMotion(1.2), BlendMotion()], ids=["polynomial", "blend"])
def test_extra_limits_are_kept(dyn, model):
    free = optimize_move(dyn, model, START, END, slack_s=0.2, deviation=False)
    assert free.status == "optimized"
    spec = MoveSpec()
    ev_free = evaluate(dyn, model.run(dyn, START, spec.rewritten(free.via_deg, END, free.via_vel_percent,
                                                                 free.via_acc_percent)))
    keep = OneSide(1.0 if OneSide(1.0).side(ev_free).max() > 0.5 else -1.0)
    assert keep.breach(ev_free) is not None  # the free optimum is on the forbidden side
    res = optimize_move(dyn, model, START, END, slack_s=0.2, extra_limits=[keep], deviation=False)
    segments = spec.rewritten(res.via_deg, END, res.via_vel_percent, res.via_acc_percent)
    ev = evaluate(dyn, model.run(dyn, START, segments))
    assert first_breach(ev, [keep, *standard_limits(dyn.desc)]) is None
    assert res.energy_optimized_j <= res.energy_initial_j


def test_polynomial_keeps_the_first_wave_figure():
    res = optimize_move(build_dynamics(friction=False), PolynomialMotion(1.2), START, END)
    assert res.energy_optimized_j == pytest.approx(2108.2, abs=0.1)  # domain.md: <= 2108.3 J (13.1 %)
    assert res.motion == "polynomial" and res.time_change_s == 0


def _point_program(point):
    """The program a trade-off point stands for: the original unless optimised."""
    spec = MoveSpec()
    if point.status != "optimized":
        return spec.original(END)
    return spec.rewritten(np.array(point.via_deg), END, point.via_vel_percent, point.via_acc_percent)


def test_tradeoff_never_rises_and_keeps_each_budget(dyn):
    """Each point's program re-run here has its energy and keeps its budget; the curve never
    rises; with 0.2 s the via's slower PDAT buys a saving the 2 % budget does not allow."""
    model = BlendMotion()
    points = tradeoff(dyn, model, START, END, parse_slacks("0.2,0,0.1"))
    assert [p.slack_s for p in points] == [0.0, 0.1, 0.2]
    energies = [p.energy_j for p in points]
    assert all(b <= a + 1e-9 for a, b in zip(energies, energies[1:], strict=False))
    d0, *_, e0 = _independent(dyn, model, MoveSpec().original(END))
    for p in points:
        d, speed, torque, e = _independent(dyn, model, _point_program(p))
        assert p.energy_j == pytest.approx(e) and p.duration_s == pytest.approx(d)
        assert d <= time_budget(d0, slack_s=p.slack_s) + 1e-6 and speed <= 1 + 1e-6 and torque <= 1
    assert points[-1].status == "optimized" and points[-1].energy_j < 0.95 * e0
    with pytest.raises(ValueError):
        parse_slacks("0,-1")


def test_tradeoff_on_the_controller_motion_reaches_the_slack_figure(dyn):
    """The thesis move on the executed motion: seeded only with the budget-0 optimum, the 0.2 s
    point stayed at 1961 J while --slack 0.2 alone finds 1937 J (README); the points re-run
    here keep their budgets."""
    from krlopt.motion.controller import ControllerMotion

    model = ControllerMotion()
    points = tradeoff(dyn, model, START, END, [0.0, 0.2])
    d0, *_, e0 = _independent(dyn, model, MoveSpec().original(END))
    for p in points:
        d, _, _, e = _independent(dyn, model, _point_program(p))
        assert p.energy_j == pytest.approx(e, rel=1e-9) and d <= time_budget(d0, slack_s=p.slack_s) + 1e-6
    assert points[0].energy_j == pytest.approx(2105.2, abs=0.5)  # README: --slack 0
    assert points[1].energy_j <= 1937.0  # README: --slack 0.2 alone


def test_torque_limit_on_the_controller_motion(dyn):
    from krlopt.motion.controller import ControllerMotion

    model = ControllerMotion()
    ev = evaluate(dyn, model.run(dyn, START, MoveSpec().original(END)))
    peak = np.abs(ev.tau).max(axis=0)
    low = peak.copy()
    low[1] *= 0.9
    assert TorqueLimit(peak * 1.01).breach(ev) is None
    assert "torque limit of A2" in TorqueLimit(low).breach(ev)
    assert energy(ev.power, ev.motion.energy_dt_s, "dc-bus") > 0


@pytest.mark.parametrize("energy_model", ["regen", "grid"])
def test_start_equal_to_end_is_no_improvement_not_a_crash(dyn, energy_model):
    """Nothing to optimise when no axis moves: the models whose original energy is not 0
    (regen, grid: the holding power) used to reach SLSQP with no variables and crash."""
    from krlopt.motion.controller import ControllerMotion

    for slack in (0.0, 0.1):
        res = optimize_move(dyn, ControllerMotion(), START, START, energy_model=energy_model, slack_s=slack)
        assert res.status.value == "no-improvement"
        assert np.array_equal(res.via_deg, START) and res.energy_optimized_j == res.energy_initial_j


@dataclass
class _Counting:
    """Wraps a motion model and records each run's (number of segments, step)."""

    inner: object
    name: str = "counting"

    def __post_init__(self):
        self.calls = []

    def run(self, dyn, start_deg, segments, tool=None, step=0.004):
        self.calls.append((len(segments), round(step, 9)))
        return self.inner.run(dyn, start_deg, segments, tool=tool, step=step)


def test_the_original_program_is_run_once_per_grid_with_slack(dyn, monkeypatch):
    """With slack the solve at the original's time seeds the search: it shares the original
    program's runs (fine and search grid) and the polynomial hint at the original's duration
    instead of computing them again; the result is the same."""
    import krlopt.optimize.solve as solve

    model = _Counting(BlendMotion())
    durations = []
    real = solve.optimize_via

    def hint(*a, **k):
        durations.append(k["duration"])
        return real(*a, **k)

    monkeypatch.setattr(solve, "optimize_via", hint)
    res = optimize_move(dyn, model, START, END, slack_s=0.1, deviation=False)
    assert res.status.value == "optimized"
    assert model.calls.count((1, 0.004)) == 1 and model.calls.count((1, 0.008)) == 1
    assert len(durations) == len(set(durations))  # each polynomial hint once
    # the evaluations reported are the motions really run
    assert res.evaluations == len(model.calls)
    # handing the original in runs it on the fine grid not at all, and changes nothing
    original = res.original
    independent = BlendMotion().run(dyn, START, MoveSpec().original(END))
    assert np.array_equal(original.motion.q, independent.q)
    again = _Counting(BlendMotion())
    res2 = optimize_move(dyn, again, START, END, slack_s=0.1, deviation=False, original=original)
    assert again.calls.count((1, 0.004)) == 0
    assert np.array_equal(res2.via_deg, res.via_deg) and res2.energy_optimized_j == res.energy_optimized_j
    with pytest.raises(ValueError, match="not the move"):
        optimize_move(dyn, again, START, END + 1.0, original=original)


def test_deviation_is_the_distance_to_the_nearest_reference_sample(dyn):
    """DeviationLimit (a KD-tree over the reference path) against all pairs computed here."""
    from krlopt.optimize.limits import DeviationLimit
    from krlopt.robot.kinematics import tcp_positions

    rng = np.random.default_rng(3)
    s = np.linspace(0.0, 1.0, 157)[:, None]
    reference = START + s * (END - START)
    path = reference[::3] + rng.normal(0.0, 8.0, reference[::3].shape)
    limit = DeviationLimit(dyn.desc, reference, 100.0)
    a, b = tcp_positions(dyn.desc, path), tcp_positions(dyn.desc, reference)
    brute = np.sqrt(((a[:, None, :] - b[None, :, :]) ** 2).sum(-1)).min(axis=1)
    assert np.allclose(limit.distances_of(path), brute, rtol=1e-12, atol=1e-9)
    assert np.allclose(limit.distances_of(reference), 0.0, atol=1e-9)
