"""ViaProblem: analytic gradients vs finite differences, exact linear limits as bounds."""

import numpy as np
import pytest

from krlopt.motion.simulate import simulate
from krlopt.optimize.problem import ViaProblem

from ..motion.standin import PinStandIn

START = np.array([-53.8, -70.34, 98.82, -69.87, -58.7, 55.7])
END = np.array([-7.61, -119.27, 88.49, 10.27, 32.41, -10.19])
VIA = np.array([-30.0, -90.0, 95.0, -20.0, -30.0, 20.0])


@pytest.fixture(scope="module")
def dyn():
    return PinStandIn()


def _fd(fun, x, h=1e-5):
    cols = []
    for j in range(6):
        e = np.zeros(6)
        e[j] = h
        cols.append((np.asarray(fun(x + e)) - np.asarray(fun(x - e))) / (2 * h))
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("model,eps", [("dc-bus", 1.0), ("dc-bus", 0.0), ("per-axis", 1.0), ("regen", 1.0)])
def test_gradient_matches_finite_differences(dyn, model, eps):
    p = ViaProblem(dyn, START, END, 1.2, 0.01, model, smoothing_w=eps)
    g = p.gradient(VIA)
    fd = _fd(p.objective, VIA)
    assert np.allclose(g, fd, rtol=1e-5, atol=1e-6 * max(np.abs(fd).max(), abs(p.objective(VIA)), 1.0))


def test_regen_gradient_vanishes(dyn):
    """Net work of a rest-to-rest move is the potential energy change: no via dependence."""
    dc = ViaProblem(dyn, START, END, 1.2, 0.01, "dc-bus").gradient(VIA)
    rg = ViaProblem(dyn, START, END, 1.2, 0.01, "regen").gradient(VIA)
    assert np.abs(rg).max() < 1e-4 * np.abs(dc).max()


def test_smoothed_objective_is_tight(dyn):
    p = ViaProblem(dyn, START, END, 1.2, 0.01, "dc-bus", smoothing_w=1.0)
    assert 0 <= p.objective(VIA) - p.energy(VIA) <= 0.5 * 1.0 * 0.01 * p.basis.samples


def test_energy_is_the_simulated_energy(dyn):
    p = ViaProblem(dyn, START, END, 1.2, 0.01, "per-axis")
    sim = simulate(dyn, START, END, VIA, 1.2, 0.01, "per-axis")
    assert p.energy(VIA) == pytest.approx(sim.energy_j)


def test_torque_jacobian_matches_finite_differences(dyn):
    p = ViaProblem(dyn, START, END, 1.2, 0.01, torque_limits=True)
    jac = p.torque_constraint_jacobian(VIA)
    fd = _fd(p.torque_constraint, VIA)
    assert jac.shape == (p.basis.samples * 6, 6)
    assert np.allclose(jac, fd, atol=1e-8)


def test_cache_shares_one_dynamics_evaluation(dyn):
    p = ViaProblem(dyn, START, END, 1.2, 0.01)
    p.objective(VIA), p.gradient(VIA), p.torque_constraint(VIA), p.torque_constraint_jacobian(VIA)
    assert p.evaluations == 2  # one torques call, one derivatives call


def test_thesis_bounds_without_limits():
    p = ViaProblem(PinStandIn(), START, END, 1.2, speed_limits=False)
    assert np.allclose(p.lower, np.minimum(START, END)) and np.allclose(p.upper, np.maximum(START, END))


def _speeds_ok(dyn, via, limit, duration):
    sim = simulate(dyn, START, END, via, duration, 0.004)
    return bool(np.all(sim.peak_speed_deg_s <= limit + 1e-9))


def test_speed_limits_become_exact_bounds(dyn):
    # A short move time makes the speed interval tighter than the thesis box on some axes.
    duration = 1.0
    p = ViaProblem(dyn, START, END, duration, speed_limits=True)
    limit = dyn.desc.speed_deg_s
    tighter = (p.lower > p.box[0] + 1e-6) | (p.upper < p.box[1] - 1e-6)
    assert tighter.any()
    for j in np.flatnonzero(tighter):
        for edge, outward in ((p.lower, -1.0), (p.upper, 1.0)):
            if edge is p.lower and not p.lower[j] > p.box[0][j] + 1e-6:
                continue
            if edge is p.upper and not p.upper[j] < p.box[1][j] - 1e-6:
                continue
            via = p.mid.copy()
            via[j] = edge[j]
            assert _speeds_ok(dyn, via, limit, duration)  # on the bound: within the limit
            via[j] += outward * 1e-3
            assert not _speeds_ok(dyn, via, limit, duration)  # just beyond: some sample too fast


def test_acceleration_limits_become_bounds():
    acc = np.full(6, 400.0)
    dyn = PinStandIn(acceleration_deg_s2=acc)
    p = ViaProblem(dyn, START, END, 1.2, speed_limits=False, accel_limits=True)
    for via in (p.lower, p.upper):
        sim = simulate(dyn, START, END, via, 1.2)
        assert np.all(sim.peak_acc_deg_s2 <= acc + 1e-9)
    assert p.margins(p.lower)["acc_deg_s2"] >= 0


def test_too_short_a_move_is_linearly_infeasible(dyn):
    p = ViaProblem(dyn, START, END, 0.5)
    assert p.linear_infeasible
