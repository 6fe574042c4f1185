"""The record one via-point optimisation hands back, with its diagnostics."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np


class Status(StrEnum):
    """How a solve ended."""

    OPTIMIZED = "optimized"  # a feasible via point that saves energy
    NO_IMPROVEMENT = "no-improvement"  # nothing feasible beat the original (midpoint) path
    INFEASIBLE_START = "infeasible-start"  # the original path already breaks a limit
    FAILED = "failed"  # the solver broke down on every start


@dataclass
class OptimizationResult:
    """Outcome of :func:`krlopt.optimize.solve.optimize_via`.

    Energies in J under ``energy_model``; ``via_deg`` (6,) controller degrees (the midpoint
    unless OPTIMIZED); margins are minima over all samples and axes of limit - |value|
    (speed against limit x VEL %; acceleration None when the robot has no such limits).
    """

    status: Status
    message: str
    energy_model: str
    duration_s: float
    samples: int
    via_deg: np.ndarray
    midpoint_deg: np.ndarray
    energy_initial_j: float
    energy_optimized_j: float
    speed_margin_deg_s: float
    acc_margin_deg_s2: float | None
    torque_margin_nm: float
    max_tcp_deviation_mm: float | None
    iterations: int
    evaluations: int
    wall_s: float
    starts: int
    energies_initial: dict[str, float] = field(default_factory=dict)
    energies_optimized: dict[str, float] = field(default_factory=dict)
    adjusted: str | None = None  # "thesis" when eq. 5.13 was applied
    motion: str = "polynomial"  # the motion model the energies and durations come from
    duration_before_s: float | None = None  # the original move as the model runs it [s]
    duration_after_s: float | None = None  # the move through the via point [s]
    via_vel_percent: float | None = None  # the via's own PDAT VEL/ACC (None: the move's)
    via_acc_percent: float | None = None
    # the original program as evaluated on the fine grid (a MotionEvaluation; executed motions
    # only): the report's "before" without running it again
    original: object = field(default=None, repr=False, compare=False)
    # robust optimisation: per model case (controller variant) its name and before/after figures,
    # {"name", "energy_initial_j", "energy_optimized_j", "duration_before_s", "duration_after_s"}
    variants: list = field(default_factory=list)

    @property
    def saving_j(self) -> float:
        return self.energy_initial_j - self.energy_optimized_j

    @property
    def saving_pct(self) -> float:
        return 100.0 * self.saving_j / self.energy_initial_j if self.energy_initial_j else 0.0

    @property
    def time_change_s(self) -> float | None:
        if self.duration_before_s is None or self.duration_after_s is None:
            return None
        return self.duration_after_s - self.duration_before_s

    def via_dict(self) -> dict[str, float]:
        return {f"a{i + 1}": float(v) for i, v in enumerate(self.via_deg)}

    def to_dict(self) -> dict:
        """Plain JSON-ready numbers (cli.md names where they exist)."""
        return {
            "status": self.status.value,
            "message": self.message,
            "energy_model": self.energy_model,
            "duration_s": self.duration_s,
            "samples": self.samples,
            "via": self.via_dict(),
            "energy_initial_j": self.energy_initial_j,
            "energy_optimized_j": self.energy_optimized_j,
            "saving_j": self.saving_j,
            "saving_pct": self.saving_pct,
            "energies_initial_j": dict(self.energies_initial),
            "energies_optimized_j": dict(self.energies_optimized),
            "speed_margin_min_deg_s": self.speed_margin_deg_s,
            "acc_margin_min_deg_s2": self.acc_margin_deg_s2,
            "torque_margin_min_nm": self.torque_margin_nm,
            "max_tcp_deviation_mm": self.max_tcp_deviation_mm,
            "adjusted": self.adjusted,
            "motion": self.motion,
            "duration_before_s": self.duration_before_s,
            "duration_after_s": self.duration_after_s,
            "time_change_s": self.time_change_s,
            "via_vel_percent": self.via_vel_percent,
            "via_acc_percent": self.via_acc_percent,
            "variants": [dict(v) for v in self.variants],
            "optimizer": {
                "iterations": self.iterations,
                "evaluations": self.evaluations,
                "wall_s": self.wall_s,
                "starts": self.starts,
            },
        }
