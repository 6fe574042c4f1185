"""Reference figures of domain.md section 6 on the real model (thesis move, CAD set, 1.2 s, 4 ms)."""

import numpy as np
import pytest

from krlopt.motion.simulate import simulate
from krlopt.optimize.problem import ViaProblem
from krlopt.optimize.solve import optimize_via
from krlopt.robot import dynamics

START = np.array([-53.8, -70.34, 98.82, -69.87, -58.7, 55.7])
END = np.array([-7.61, -119.27, 88.49, 10.27, 32.41, -10.19])
MID = (START + END) / 2
THESIS_OPT = np.array([-25.0007, -96.0711, 8.8200 + 90, 10.2700, -47.7822, -10.1900])
ADJUSTED = np.concatenate([THESIS_OPT[:3], (THESIS_OPT[3:] + MID[3:]) / 2])


@pytest.fixture(scope="module")
def dyn():
    return dynamics.build_dynamics(friction=False)


def test_midpoint_energies(dyn):
    sim = simulate(dyn, START, END, duration=1.2)
    assert sim.samples == 301
    assert sim.energies["per-axis"] == pytest.approx(2878.7, rel=0.002)
    assert sim.energies["dc-bus"] == pytest.approx(2426.5, rel=0.002)


def test_thesis_adjusted_point(dyn):
    sim = simulate(dyn, START, END, ADJUSTED, duration=1.2)
    assert sim.energies["dc-bus"] == pytest.approx(2143.7, rel=0.002)


def test_gradient_matches_finite_differences(dyn):
    p = ViaProblem(dyn, START, END, 1.2)
    via = ADJUSTED + 0.37
    g = p.gradient(via)
    h = 1e-5
    fd = np.array([(p.objective(via + h * e) - p.objective(via - h * e)) / (2 * h) for e in np.eye(6)])
    assert np.allclose(g, fd, rtol=1e-5, atol=1e-5 * np.abs(fd).max())
    jac = p.torque_constraint_jacobian(via)
    con = p.torque_constraint
    fdj = np.stack([(con(via + h * e) - con(via - h * e)) / (2 * h) for e in np.eye(6)], -1)
    assert np.allclose(jac, fdj, atol=1e-7)


def _check_every_sample(dyn, res, vel=100.0):
    sim = simulate(dyn, START, END, res.via_deg, duration=res.duration_s)
    desc = dyn.desc
    assert np.all(np.abs(sim.qd) <= desc.speed_deg_s * vel / 100 + 1e-9)
    assert np.all(np.abs(sim.tau) <= desc.torque_nm)
    assert res.speed_margin_deg_s >= 0 and res.torque_margin_nm >= 0
    lo, hi = np.minimum(START, END), np.maximum(START, END)
    assert np.all(res.via_deg >= lo - 1e-9) and np.all(res.via_deg <= hi + 1e-9)
    assert sim.energy_j == pytest.approx(res.energy_optimized_j)


def test_optimum_within_thesis_bounds_and_limits(dyn):
    res = optimize_via(dyn, START, END, duration=1.2)
    assert res.status.value == "optimized"
    assert res.energy_initial_j == pytest.approx(2426.5, rel=0.002)
    assert res.energy_optimized_j <= 2112.0
    _check_every_sample(dyn, res)
    assert res.max_tcp_deviation_mm is not None and res.max_tcp_deviation_mm > 0


def test_max_deviation_is_respected(dyn):
    free = optimize_via(dyn, START, END, duration=1.2, starts=1)
    limit = 0.5 * free.max_tcp_deviation_mm
    res = optimize_via(dyn, START, END, duration=1.2, starts=1, max_deviation_mm=limit)
    assert res.status.value == "optimized"
    assert res.max_tcp_deviation_mm <= limit + 1e-6
    assert free.energy_optimized_j <= res.energy_optimized_j < res.energy_initial_j
    _check_every_sample(dyn, res)


def test_thesis_adjustment_record(dyn):
    res = optimize_via(dyn, START, END, duration=1.2, starts=1, adjust="thesis", speed_limits=False)
    assert res.adjusted == "thesis"
    assert res.energy_optimized_j < res.energy_initial_j


def test_thesis2023_reproduces_the_thesis_optimum():
    dyn = dynamics.build_dynamics(model="thesis2023")  # part of the project: missing is a failure
    mid = simulate(dyn, START, END, duration=1.2, energy_model="per-axis")
    assert mid.energy_j == pytest.approx(2001.3, rel=0.002)
    opt = np.array([-24.8857, -96.0716, 8.8200 + 90, 10.2700, -47.5666, -10.1900])
    at_opt = simulate(dyn, START, END, opt, 1.2, energy_model="per-axis")
    assert at_opt.energy_j == pytest.approx(1807.4, rel=0.002)
    adj = simulate(dyn, START, END, ADJUSTED, 1.2, energy_model="per-axis")
    assert adj.energy_j == pytest.approx(1858.3, rel=0.002)
    p = ViaProblem(dyn, START, END, 1.2, energy_model="per-axis")  # gradient through dyn.jvp
    h, via = 1e-5, ADJUSTED + 0.37
    fd = np.array([(p.objective(via + h * e) - p.objective(via - h * e)) / (2 * h) for e in np.eye(6)])
    assert np.allclose(p.gradient(via), fd, rtol=1e-5, atol=1e-5 * np.abs(fd).max())
    res = optimize_via(dyn, START, END, duration=1.2, energy_model="per-axis", speed_limits=False,
                       torque_limits=False, deviation=False)
    assert res.energy_optimized_j <= 1807.5


# Plant-like moves (drawn as benchmarks/plant.py draws them); the first one's SLSQP optimum breaks
# a torque limit by a hair, which once cost 390 J when the candidate was halved towards the midpoint.
PLANT_MOVES = [
    ([73.2, -69.6, 90.92, -38.56, -80.29, -27.99], [-21.97, -107.74, 62.93, 89.85, 27.43, -63.72]),
    ([-15.61, -61.29, 113.86, 61.96, -19.37, -1.67], [42.41, -106.96, 93.34, -41.14, 68.34, -104.59]),
    ([-116.51, -63.34, 65.15, 62.09, -23.78, 108.25], [-24.14, -63.18, 93.37, -46.78, 43.46, 41.85]),
]


@pytest.mark.parametrize("start,end", PLANT_MOVES)
def test_default_starts_find_what_three_starts_find(dyn, start, end):
    start, end = np.array(start), np.array(end)
    res = optimize_via(dyn, start, end, deviation=False)  # adaptive: more starts only when in doubt
    three = optimize_via(dyn, start, end, deviation=False, starts=3)
    assert three.starts == 3 and 1 <= res.starts <= 3
    assert res.status.value == "optimized"
    assert res.energy_optimized_j <= three.energy_optimized_j + 0.05
    sim = simulate(dyn, start, end, res.via_deg, duration=res.duration_s)
    assert np.all(np.abs(sim.tau) <= dyn.desc.torque_nm)
    assert np.all(np.abs(sim.qd) <= dyn.desc.speed_deg_s + 1e-9)
    assert sim.energy_j == pytest.approx(res.energy_optimized_j)


def test_a_move_that_needs_no_energy_is_not_solved(dyn):
    start = np.array([44.21, -86.81, 73.31, 25.37, -70.72, 46.13])
    end = np.array([32.49, -91.17, 107.91, -55.08, -19.72, 71.5])
    assert simulate(dyn, start, end).energies["dc-bus"] == 0.0  # braking all the way: nothing to save
    res = optimize_via(dyn, start, end, deviation=False)
    assert res.status.value == "no-improvement" and res.iterations == 0
    assert np.allclose(res.via_deg, (start + end) / 2)
