"""Speed of the via-point objective, its gradient and one optimised move (run by hand).

    /tmp/venv/bin/python benchmarks/bench_optimize.py [repeats]

Each figure is printed next to a plain baseline in the same process: the objective through a
per-sample ``pin.rnea`` loop, the gradient by central finite differences of the objective,
and the move optimised by SLSQP with scipy's finite-difference gradient on the loop objective.
Thesis move, right model (CAD set, compensation), 1.2 s, 4 ms, dc-bus energy.
"""

from __future__ import annotations

import statistics
import sys
import time

import numpy as np
from scipy.optimize import minimize

from krlopt.motion.energy import dc_bus
from krlopt.optimize.problem import DEG, ViaProblem
from krlopt.optimize.solve import optimize_via
from krlopt.robot.dynamics import build_dynamics

START = np.array([-53.8, -70.34, 98.82, -69.87, -58.7, 55.7])
END = np.array([-7.61, -119.27, 88.49, 10.27, 32.41, -10.19])


def timed(fn, repeats):
    """Median wall time [s] of ``fn()`` over ``repeats`` calls, and its last value."""
    times, value = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), value


def main(repeats: int = 10) -> None:
    dyn = build_dynamics()
    prob = ViaProblem(dyn, START, END, 1.2)
    b, mid = prob.basis, prob.mid
    rng = np.random.default_rng(0)
    vias = [mid + rng.uniform(-5, 5, 6) for _ in range(repeats * 20)]
    it = iter(vias)

    def baseline_energy(via):
        values = np.vstack([START, via, END]) * DEG
        q, qd, qdd = b.pos @ values, b.vel @ values, b.acc @ values
        tau = dyn.torques_reference(q, qd, qdd)
        return dc_bus(tau * qd, b.energy_dt)

    def fd_gradient(via, h=1e-4):
        return np.array([(baseline_energy(via + h * e) - baseline_energy(via - h * e)) / (2 * h)
                         for e in np.eye(6)])

    n = repeats * 5
    t_obj, _ = timed(lambda: prob.objective(next(it)), n)
    t_obj_base, _ = timed(lambda: baseline_energy(next(it)), n)
    t_grad, g = timed(lambda: prob.gradient(next(it)), n)  # fresh point: torques + derivatives
    t_grad_base, _ = timed(lambda: fd_gradient(next(it)), max(repeats // 2, 3))
    print(f"objective (301 samples)      {t_obj * 1e3:8.3f} ms   "
          f"baseline pin.rnea loop {t_obj_base * 1e3:8.3f} ms")
    print(f"gradient (torques + derivs)  {t_grad * 1e3:8.3f} ms   "
          f"baseline central FD    {t_grad_base * 1e3:8.3f} ms")

    t_move, res = timed(lambda: optimize_via(dyn, START, END, 1.2, deviation=False), repeats)
    print(f"optimised move, 3 starts     {t_move * 1e3:8.1f} ms   -> {res.energy_optimized_j:.1f} J, "
          f"{res.iterations} iterations, {res.evaluations} dynamics calls")
    t_one, res1 = timed(lambda: optimize_via(dyn, START, END, 1.2, starts=1, deviation=False), repeats)
    print(f"optimised move, 1 start      {t_one * 1e3:8.1f} ms   -> {res1.energy_optimized_j:.1f} J, "
          f"{res1.iterations} iterations")
    t_nolim, res2 = timed(
        lambda: optimize_via(dyn, START, END, 1.2, starts=1, speed_limits=False, torque_limits=False,
                             deviation=False), repeats)

    def baseline_move():
        lo, hi = np.minimum(START, END), np.maximum(START, END)
        r = minimize(baseline_energy, mid, method="SLSQP", bounds=list(zip(lo, hi, strict=True)),
                     options={"maxiter": 100, "ftol": 1e-6})
        return baseline_energy(r.x), r.nit

    t_base, (e_base, nit_base) = timed(baseline_move, max(repeats // 5, 1))
    print(f"move, no limits, 1 start     {t_nolim * 1e3:8.1f} ms   -> {res2.energy_optimized_j:.1f} J   "
          f"baseline SLSQP+FD on the loop {t_base * 1e3:8.1f} ms -> {e_base:.1f} J, {nit_base} iterations")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10)
