"""What each tenth of a second buys: the best energy of a move at several time budgets.

For an executed motion the budget is the original's executed duration x (1 + tolerance) + the
slack; for the thesis polynomial, whose duration is fixed, it is the polynomial run in the
original duration + the slack (so the two curves answer the same question).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..motion.base import PolynomialMotion
from ..robot.overlay import duration_residual_s
from .evaluate import motion_energy, run_and_evaluate
from .executed import DEFAULT_TOLERANCE, MoveSpec
from .move import optimize_move


@dataclass(frozen=True)
class TradeoffPoint:
    slack_s: float  # seconds allowed beyond the original (and its tolerance)
    duration_s: float  # of the best program found [s]
    energy_j: float  # its energy [J]
    energy_original_j: float  # the original move's [J]
    via_deg: tuple[float, ...]
    status: str
    via_vel_percent: float | None = None  # the via's PDAT (None: the move's own VEL/ACC)
    via_acc_percent: float | None = None

    @property
    def saving_pct(self) -> float:
        return 100.0 * (1.0 - self.energy_j / self.energy_original_j) if self.energy_original_j > 0 else 0.0

    def to_dict(self) -> dict:
        return {"slack_s": self.slack_s, "duration_s": self.duration_s, "energy_j": self.energy_j,
                "energy_original_j": self.energy_original_j, "saving_pct": self.saving_pct,
                "via": list(self.via_deg), "status": self.status, "via_vel_percent": self.via_vel_percent,
                "via_acc_percent": self.via_acc_percent}


def parse_slacks(text: str) -> list[float]:
    """``"0,0.05,0.1,0.2"`` -> [0.0, 0.05, 0.1, 0.2]; raises ValueError on a bad or negative entry."""
    values = [float(v) for v in text.split(",") if v.strip()]
    if not values or any(not np.isfinite(v) or v < 0 or v > 600 for v in values):
        raise ValueError(f"time budgets must be seconds from 0 to 600, comma-separated, got {text!r}")
    return sorted(set(values))


def tradeoff(dyn, motion, start_deg, end_deg, slacks, spec: MoveSpec | None = None, step: float = 0.004,
             energy_model: str = "dc-bus", time_tolerance: float = DEFAULT_TOLERANCE, tool=None,
             max_deviation_mm: float | None = None, slow_via: bool | None = None) -> list[TradeoffPoint]:
    """The best energy found at each slack [s] (``slacks`` ascending). On executed motions each
    budget is searched twice, seeded with the previous budget's optimum (the curve never rises)
    and on its own as ``--slack`` searches it (the search is derivative-free with a bounded
    number of runs: either can find the lower point); the better of the two is the point."""
    spec = MoveSpec() if spec is None else spec
    original = run_and_evaluate(dyn, motion, start_deg, spec.original(end_deg), tool=tool, step=step)
    e_original = motion_energy(original, energy_model)
    executed = not isinstance(motion, PolynomialMotion)
    margin = duration_residual_s(dyn.desc) if executed else 0.0  # a calibration's, as optimize takes it

    def search(model, extra, seeds):
        return optimize_move(dyn, model, start_deg, end_deg, spec, step=step, energy_model=energy_model,
                             time_tolerance=time_tolerance, slack_s=extra, time_margin_s=margin,
                             slow_via=slow_via, tool=tool,
                             max_deviation_mm=max_deviation_mm, deviation=False, seeds=seeds,
                             original=original if executed else None)

    def better(a, b):
        if str(b.status.value) != "optimized":
            return a
        return b if str(a.status.value) != "optimized" or b.energy_optimized_j < a.energy_optimized_j else a

    points, seeds = [], []
    for slack in sorted(slacks):  # in increasing order: each optimum seeds the next (the curve never rises)
        if executed:
            model, extra = motion, float(slack)
        else:
            model, extra = PolynomialMotion(motion.duration_s + float(slack)), 0.0
        res = search(model, extra, list(seeds))
        if executed and seeds and extra > 0:  # and on its own, as --slack searches it
            res = better(res, search(model, extra, []))
        if str(res.status.value) == "optimized" and executed:
            seeds = [(res.via_deg, res.via_vel_percent, res.via_acc_percent)]
        points.append(TradeoffPoint(float(slack), float(res.duration_after_s), float(res.energy_optimized_j),
                                    e_original, tuple(map(float, res.via_deg)), str(res.status.value),
                                    _float(res.via_vel_percent), _float(res.via_acc_percent)))
    return points


def _float(value) -> float | None:
    return None if value is None else float(value)
