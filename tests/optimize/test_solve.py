"""optimize_via on a stand-in model: never worse than the midpoint, every limit at every sample."""

import numpy as np
import pytest

from krlopt.motion.simulate import simulate
from krlopt.optimize.problem import ViaProblem
from krlopt.optimize.result import Status
from krlopt.optimize.solve import optimize_via

from ..motion.standin import PinStandIn

START = np.array([-53.8, -70.34, 98.82, -69.87, -58.7, 55.7])
END = np.array([-7.61, -119.27, 88.49, 10.27, 32.41, -10.19])
STEP = 0.02


@pytest.fixture(scope="module")
def dyn():
    return PinStandIn()


def _all_samples_ok(dyn, res):
    sim = simulate(dyn, START, END, res.via_deg, res.duration_s, STEP)
    assert np.all(np.abs(sim.qd) <= dyn.desc.speed_deg_s + 1e-9)
    assert np.all(np.abs(sim.tau) <= dyn.desc.torque_nm)
    assert sim.energy_j == pytest.approx(res.energy_optimized_j)


def test_optimum_beats_midpoint_and_keeps_limits(dyn):
    res = optimize_via(dyn, START, END, 1.2, STEP, deviation=False)
    assert res.status is Status.OPTIMIZED
    mid = simulate(dyn, START, END, None, 1.2, STEP)
    assert res.energy_initial_j == pytest.approx(mid.energy_j)
    assert res.energy_optimized_j < res.energy_initial_j
    assert res.speed_margin_deg_s >= 0 and res.torque_margin_nm >= 0
    _all_samples_ok(dyn, res)
    d = res.to_dict()
    assert d["saving_j"] == pytest.approx(res.energy_initial_j - res.energy_optimized_j)
    assert d["optimizer"]["evaluations"] > 0 and d["optimizer"]["wall_s"] > 0


def test_tight_torque_limits_hold_at_every_sample():
    free = optimize_via(PinStandIn(), START, END, 1.2, STEP, deviation=False, torque_limits=False)
    peak = simulate(PinStandIn(), START, END, free.via_deg, 1.2, STEP).peak_torque_nm
    mid_peak = simulate(PinStandIn(), START, END, None, 1.2, STEP).peak_torque_nm
    limits = np.maximum(mid_peak * 1.02, 0.5 * (mid_peak + peak))  # midpoint feasible, free optimum not
    assert np.any(peak > limits)
    dyn = PinStandIn(torque_nm=limits)
    res = optimize_via(dyn, START, END, 1.2, STEP, deviation=False)
    assert res.energy_optimized_j <= res.energy_initial_j
    _all_samples_ok(dyn, res)


@pytest.mark.parametrize("model", ["dc-bus", "per-axis"])
def test_never_worse_than_midpoint_from_every_start(dyn, model):
    res = optimize_via(dyn, START, END, 1.2, STEP, model, starts=5, deviation=False)
    prob = ViaProblem(dyn, START, END, 1.2, STEP, model)
    assert res.energy_optimized_j <= prob.energy(prob.mid) + 1e-12
    assert res.starts == 5


def test_too_short_a_move_is_an_infeasible_start(dyn):
    res = optimize_via(dyn, START, END, 0.5, STEP, deviation=False)
    assert res.status is Status.INFEASIBLE_START
    assert np.allclose(res.via_deg, (START + END) / 2) and res.energy_optimized_j == res.energy_initial_j


def test_axis_without_motion_stays_fixed(dyn):
    end = END.copy()
    end[2] = START[2]
    res = optimize_via(dyn, START, end, 1.2, STEP, deviation=False)
    assert res.via_deg[2] == START[2]


def test_thesis_adjustment_averages_the_wrist(dyn):
    plain = optimize_via(dyn, START, END, 1.2, STEP, deviation=False, speed_limits=False, starts=1)
    adj = optimize_via(dyn, START, END, 1.2, STEP, deviation=False, speed_limits=False, starts=1,
                       adjust="thesis")
    mid = (START + END) / 2
    assert adj.status is Status.OPTIMIZED and adj.adjusted == "thesis"
    assert np.allclose(adj.via_deg[:3], plain.via_deg[:3])
    assert np.allclose(adj.via_deg[3:], 0.5 * (plain.via_deg[3:] + mid[3:]))
    with pytest.raises(ValueError):
        optimize_via(dyn, START, END, 1.2, STEP, deviation=False, adjust="other")


def test_default_is_one_start_when_the_first_solve_is_clean(dyn):
    res = optimize_via(dyn, START, END, 1.2, STEP, deviation=False)
    three = optimize_via(dyn, START, END, 1.2, STEP, deviation=False, starts=3)
    assert res.starts == 1 and three.starts == 3
    assert res.energy_optimized_j <= three.energy_optimized_j + 1e-3 * abs(three.energy_optimized_j)
