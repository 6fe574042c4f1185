"""Solve the via-point problem with scipy's SLSQP from a few deterministic starts.

The result is never worse than the original path: the midpoint via *is* the original PTP
move, so a candidate only wins when it is feasible at every sample and saves energy.
``max_deviation_mm`` is a nonlinear SLSQP constraint on the TCP distance to the original
path at every sample (Jacobian by forward differences of the vectorised forward kinematics,
which has no analytic Jacobian), and is re-checked afterwards: a candidate beyond it is
pulled back towards the midpoint until it holds.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
from scipy.optimize import minimize

from ..motion.duration import estimate_duration
from ..motion.energy import all_energies
from ..motion.trajectory import DEFAULT_STEP_S, trajectory
from .problem import ViaProblem
from .result import OptimizationResult, Status

# Fixed interior starts besides the midpoint, as fractions of each free axis' interval.
START_FRACTIONS = (
    (0.25, 0.75, 0.25, 0.75, 0.25, 0.75),
    (0.75, 0.25, 0.75, 0.25, 0.75, 0.25),
    (0.25, 0.25, 0.25, 0.25, 0.25, 0.25),
    (0.75, 0.75, 0.75, 0.75, 0.75, 0.75),
)
ADJUSTMENTS = (None, "thesis")
TORQUE_SCREEN = 0.5  # torque rows with margin 1 - |tau|/limit below this go to SLSQP first


class _Deviation:
    """Max TCP distance [mm] of a via's path to the original one, sample by sample."""

    def __init__(self, problem: ViaProblem, tool=None):
        from ..robot.kinematics import tcp_positions

        self._fk = tcp_positions
        self.problem, self.tool = problem, tool
        self.reference = self._positions(problem.mid)

    def _positions(self, via):
        p = self.problem
        q = trajectory(p.start, p.end, via, p.basis.duration, p.basis.step).q
        return np.asarray(self._fk(p.desc, q, tool=self.tool), dtype=float)

    def distances(self, via) -> np.ndarray:
        return np.linalg.norm(self._positions(via) - self.reference, axis=1)

    def max(self, via) -> float:
        return float(self.distances(via).max())


def _thesis_adjust(via, mid):
    """The thesis' eq. 5.13: axes 4-6 to the mean of the optimum and the midpoint."""
    out = np.array(via, dtype=float)
    out[3:6] = 0.5 * (out[3:6] + mid[3:6])
    return out


def optimize_via(
    dyn,
    start_deg,
    end_deg,
    duration: float | None = None,
    step: float = DEFAULT_STEP_S,
    energy_model: str = "dc-bus",
    vel_percent: float = 100.0,
    speed_limits: bool = True,
    accel_limits: bool = True,
    torque_limits: bool = True,
    max_deviation_mm: float | None = None,
    tool=None,
    adjust: str | None = None,
    starts: int = 3,
    maxiter: int = 100,
    ftol: float = 1e-8,
    smoothing_w: float = 1.0,
    deviation: bool = True,
) -> OptimizationResult:
    """Find the energy-optimal via point of the move start -> end [controller deg].

    ``duration`` [s] defaults to the synchronous-PTP estimate; ``starts`` counts the midpoint
    plus ``starts - 1`` fixed interior points; ``adjust="thesis"`` applies eq. 5.13 to the
    optimum; ``deviation=False`` skips the TCP deviation figure (no kinematics needed).
    """
    t0 = time.perf_counter()
    if adjust not in ADJUSTMENTS:
        raise ValueError(f"unknown adjustment {adjust!r} (known: thesis)")
    if duration is None:
        duration = estimate_duration(dyn.desc, start_deg, end_deg, vel_percent=vel_percent)
    prob = ViaProblem(
        dyn, start_deg, end_deg, duration, step, energy_model, vel_percent,
        speed_limits, accel_limits, torque_limits, smoothing_w,
    )
    mid = prob.mid
    e0 = prob.energy(mid)
    dev = _Deviation(prob, tool) if (deviation or max_deviation_mm is not None) else None

    def finish(status, message, via, iterations=0, used_starts=0, adjusted=None):
        m = prob.margins(via)
        return OptimizationResult(
            status=status,
            message=message,
            energy_model=energy_model,
            duration_s=prob.basis.duration,
            samples=prob.basis.samples,
            via_deg=np.array(via, dtype=float),
            midpoint_deg=mid.copy(),
            energy_initial_j=e0,
            energy_optimized_j=prob.energy(via),
            speed_margin_deg_s=m["speed_deg_s"],
            acc_margin_deg_s2=m["acc_deg_s2"],
            torque_margin_nm=m["torque_nm"],
            max_tcp_deviation_mm=None if dev is None else dev.max(via),
            iterations=iterations,
            evaluations=prob.evaluations,
            wall_s=time.perf_counter() - t0,
            starts=used_starts,
            energies_initial=all_energies(prob.evaluate(mid).power, prob.dt),
            energies_optimized=all_energies(prob.evaluate(via).power, prob.dt),
            adjusted=adjusted,
        )

    if prob.linear_infeasible or not prob.feasible(np.clip(mid, prob.lower, prob.upper)):
        m = prob.margins(mid)
        return finish(Status.INFEASIBLE_START, f"the original path breaks a limit: margins {m}", mid)

    lower, upper = prob.lower, prob.upper
    free = upper - lower > 1e-9
    template = np.clip(mid, lower, upper)
    scale = 1.0 / max(abs(e0), 1.0)
    # SLSQP works on x in [0, 1] per free axis (via = lower + x * width): unit scaling.
    lo_f, width = lower[free], (upper - lower)[free]

    def full(x):
        v = template.copy()
        v[free] = lo_f + np.clip(x, 0.0, 1.0) * width
        return v

    def ok(via):
        if not prob.feasible(via):
            return False
        return max_deviation_mm is None or dev.max(via) <= max_deviation_mm

    def torque_rows(rows):
        return {
            "type": "ineq",
            "fun": lambda x: prob.torque_constraint(full(x))[rows],
            "jac": lambda x: prob.torque_constraint_jacobian(full(x))[rows][:, free] * width,
        }

    constraints = []
    if max_deviation_mm is not None:
        limit2 = float(max_deviation_mm) ** 2

        def dev_fun(x):
            return 1.0 - dev.distances(full(x)) ** 2 / limit2

        def dev_jac(x, h=1e-6):
            base = dev_fun(x)
            cols = []
            for j in range(len(x)):
                xh = np.array(x, dtype=float)
                xh[j] += h if xh[j] + h <= 1.0 else -h
                cols.append((dev_fun(xh) - base) / (xh[j] - x[j]))
            return np.column_stack(cols)

        constraints.append({"type": "ineq", "fun": dev_fun, "jac": dev_jac})

    x_starts = [(template[free] - lo_f) / np.where(free, upper - lower, 1.0)[free]]
    for frac in START_FRACTIONS[: max(starts, 1) - 1]:
        x_starts.append(np.asarray(frac, dtype=float)[free])

    def run(x0, rows):
        cons = constraints + ([torque_rows(rows)] if rows is not None and rows.any() else [])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return minimize(
                lambda x: prob.objective(full(x)) * scale,
                x0,
                jac=lambda x: prob.gradient(full(x))[free] * width * scale,
                method="SLSQP",
                bounds=[(0.0, 1.0)] * int(free.sum()),
                constraints=cons,
                options={"maxiter": maxiter, "ftol": ftol},
            )

    best_via, best_e, iterations, failures, messages = mid, e0, 0, 0, []
    if free.any():
        for x0 in x_starts:
            # Torque rows: first only those within TORQUE_SCREEN of their limit at the start
            # point (SLSQP's cost grows with the rows); if the result breaks any sample's
            # limit, solve again with every row.
            rows = None
            if prob.torque_limit is not None:
                rows = prob.torque_constraint(full(x0)) < TORQUE_SCREEN
            try:
                res = run(x0, rows)
                if rows is not None and not rows.all() and not prob.feasible(full(res.x)):
                    iterations += int(res.nit)
                    res = run(x0, np.ones_like(rows))
            except (ValueError, FloatingPointError, np.linalg.LinAlgError) as exc:
                failures += 1
                messages.append(str(exc))
                continue
            iterations += int(res.nit)
            messages.append(str(res.message))
            if not np.all(np.isfinite(res.x)):
                failures += 1
                continue
            cand = full(res.x)
            for _ in range(30):  # pull an infeasible candidate back towards the midpoint
                if ok(cand):
                    break
                cand = mid + 0.5 * (cand - mid)
            else:
                continue
            if adjust == "thesis":
                cand = _thesis_adjust(cand, mid)
                if not ok(cand):
                    continue
            e = prob.energy(cand)
            if e < best_e:
                best_via, best_e = cand, e
    n = len(x_starts) if free.any() else 0
    if failures and failures == n:
        return finish(Status.FAILED, "; ".join(messages), mid, iterations, n)
    if best_e < e0 - 1e-9 * max(abs(e0), 1.0):
        return finish(Status.OPTIMIZED, messages[-1] if messages else "", best_via, iterations, n, adjust)
    return finish(Status.NO_IMPROVEMENT, "no feasible via point beats the original path", mid, iterations, n)
