"""Optimise one move on a motion model: the optimiser's single entry point.

The model is an argument. The thesis polynomial (:class:`~krlopt.motion.base.PolynomialMotion`)
is linear in the via at a fixed duration, so it keeps its exact analytic gradients and SLSQP
(:func:`krlopt.optimize.solve.optimize_via`, every first-wave figure reproducible); any other
model (the controller's executed motion) goes to the derivative-free search of
:mod:`krlopt.optimize.executed`, with the cycle time as a :class:`~krlopt.optimize.limits.TimeBudget`.
"""

from __future__ import annotations

from ..motion.base import PolynomialMotion
from ..motion.energy import objective_model
from .executed import DEFAULT_TOLERANCE, MoveSpec, optimize_executed
from .result import OptimizationResult
from .solve import optimize_via


def optimize_move(
    dyn,
    motion,
    start_deg,
    end_deg,
    spec: MoveSpec | None = None,
    step: float = 0.004,
    energy_model: str = "dc-bus",
    time_tolerance: float = DEFAULT_TOLERANCE,
    slack_s: float = 0.0,
    time_margin_s: float = 0.0,
    slow_via: bool | None = None,
    max_deviation_mm: float | None = None,
    tool=None,
    adjust: str | None = None,
    extra_limits=(),
    limits: bool = True,
    deviation: bool = True,
    seeds=(),
    written=None,
    original=None,
    cases=None,
) -> OptimizationResult:
    """The energy-optimal via point of start -> end [controller deg] as ``motion`` runs it.

    ``energy_model`` ``grid`` is minimised as such on executed motions; the polynomial's SLSQP
    (exact gradients) minimises its DC-link part (:func:`~krlopt.motion.energy.objective_model`).
    ``time_margin_s`` is taken off the time budget's allowance (executed motions).
    ``limits=False`` drops speed, acceleration and torque limits (as the thesis optimised);
    ``extra_limits`` are further :class:`~krlopt.optimize.limits.Limit` objects (clearance,
    software limits) checked at every sample. ``adjust`` (thesis eq. 5.13) is polynomial-only.
    ``original``: the original program already evaluated on ``motion`` at ``step`` (executed
    motions: not run again; the result's ``original`` is that evaluation). ``cases``: the
    :class:`~krlopt.optimize.executed.ModelCase` (controller variants) the via must hold on,
    nominal first (executed motions; default: ``dyn`` and ``motion`` alone).
    """
    spec = MoveSpec() if spec is None else spec
    if isinstance(motion, PolynomialMotion):
        res = optimize_via(dyn, start_deg, end_deg, duration=motion.duration_s, step=step,
                           energy_model=objective_model(energy_model), vel_percent=spec.vel_percent,
                           speed_limits=limits,
                           accel_limits=limits, torque_limits=limits, max_deviation_mm=max_deviation_mm,
                           tool=tool, adjust=adjust, deviation=deviation, extra_limits=extra_limits)
        res.motion = motion.name
        res.duration_before_s = res.duration_after_s = float(res.duration_s)
        return res
    if adjust is not None:
        raise ValueError("--adjust thesis reproduces the thesis polynomial: use it with --motion polynomial")
    return optimize_executed(dyn, motion, start_deg, end_deg, spec, step=step, energy_model=energy_model,
                             time_tolerance=time_tolerance, slack_s=slack_s, time_margin_s=time_margin_s,
                             slow_via=slow_via,
                             max_deviation_mm=max_deviation_mm, tool=tool, extra_limits=extra_limits,
                             speed_limits=limits, accel_limits=limits, torque_limits=limits,
                             deviation=deviation, seeds=seeds, written=written, original=original,
                             cases=cases)
