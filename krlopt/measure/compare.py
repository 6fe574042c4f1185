"""A measured move beside the model's simulation of the same move (thesis ch. 4 and 6)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import KrlDataError
from ..motion.energy import ENERGY_MODELS
from .measure import MeasuredMove, Measurement


@dataclass
class Comparison:
    """The matched measured move, the simulation and the relative error per energy model.

    ``error_pct[model]`` = (simulated - measured) / |measured| * 100 (None when measured is 0);
    ``matched_by`` says how the move was chosen (``number``, ``duration`` or ``pose``).
    ``measured_j`` are the move's measured energies plus ``grid`` (the drive model of the robot
    description on the measured torques, speeds and accelerations). Friction (the model's, zero
    with ``--no-friction``): ``friction_j`` dissipated in the simulated move,
    ``friction_measured_j`` the same friction law on the measured speeds, and each as a share of
    the dc-bus energy (``friction_share_pct``: simulated, ``friction_measured_share_pct``: measured).
    ``simulated_duration_s`` is timed as optimize and check time a move
    (:func:`krlopt.motion.timing.move_duration`; ``forecast_duration_kind`` says which).
    """

    move: MeasuredMove
    simulation: object  # krlopt.motion.simulate.Simulation
    matched_by: str
    error_pct: dict[str, float | None]
    measured_j: dict[str, float] | None = None
    friction_measured_j: float = 0.0

    def to_dict(self) -> dict:
        from ..motion.timing import duration_kind, move_duration

        sim = self.simulation
        return {
            "move": self.move.number,
            "joined_with": self.move.last_number,
            "matched_by": self.matched_by,
            "start_deg": [float(v) for v in sim.start_deg],
            "end_deg": [float(v) for v in sim.end_deg],
            "via_deg": [float(v) for v in sim.via_deg],
            "measured_duration_s": self.move.duration_s,
            # as optimize and check time the move: to standstill, or until the next motion starts
            "simulated_duration_s": move_duration(sim),
            "forecast_duration_kind": duration_kind(sim),
            "measured_j": dict(self.measured_j or self.move.energy_j),
            "simulated_j": {k: float(v) for k, v in sim.energies.items()},
            "error_pct": dict(self.error_pct),
            "friction_j": float(sim.friction_j),
            "friction_share_pct": _share(sim.friction_j, sim.energies["dc-bus"]),
            "friction_measured_j": float(self.friction_measured_j),
            "friction_measured_share_pct": _share(self.friction_measured_j,
                                                  (self.measured_j or self.move.energy_j)["dc-bus"]),
            "measured_peak_power_w": self.move.peak_power_w,
            "simulated_peak_power_w": float(sim.power.sum(axis=1).max()),
            "pose_error_deg": float(pose_distance(self.move, sim.start_deg, sim.end_deg)),
        }


def _share(part: float, whole: float) -> float | None:
    return None if not whole > 0 else 100.0 * float(part) / float(whole)


def pose_distance(move: MeasuredMove, start_deg, end_deg) -> float:
    """Largest axis difference [deg] between a move's measured ends and given start/end."""
    return float(max(np.abs(move.start_deg - start_deg).max(), np.abs(move.end_deg - end_deg).max()))


POSE_TOLERANCE_DEG = 2.0  # a move matched by pose or duration must end within this of START/END


def pick_move(measurement: Measurement, start_deg, end_deg, number: int | None = None,
              duration: float | None = None, by_pose: bool = False,
              pose_tolerance_deg: float = POSE_TOLERANCE_DEG) -> tuple[MeasuredMove, str]:
    """The move to compare: ``number`` (1-based) if given, else (unless ``by_pose``) the one
    whose duration is closest to ``duration`` if given (moves within a millisecond of each other
    by their start and end angles), else the one whose measured start and end angles are closest
    to ``start_deg``/``end_deg``. Returns the move and how it was chosen.

    Only real moves count (:attr:`MeasuredMove.is_move`: something moved, or energy flowed).
    A move chosen by pose or duration whose ends differ from START/END by more than
    ``pose_tolerance_deg`` is an error naming the closest move: comparing a simulation with
    another move gives figures that mean nothing."""
    moves = measurement.moves
    if not moves:
        raise KrlDataError("no move found in the trace to compare with", measurement.path)
    if number is not None:
        if not 1 <= number <= len(moves):
            raise KrlDataError(f"move {number} asked for, the trace has {len(moves)} move(s)",
                               measurement.path)
        chosen = moves[number - 1]
        if not chosen.is_move:
            raise KrlDataError(f"move {number} asked for is not a move (nothing moved: 0 J, 0 W peak)",
                               measurement.path)
        return chosen, "number"
    real = [m for m in moves if m.is_move]
    # a via blended into its move: two motions of a recording that meet, taken together
    real += [a.joined(b) for a, b in zip(moves, moves[1:], strict=False)
             if a.is_move and b.is_move and b.first <= a.last + 1 and a.info is not None]
    if not real:
        raise KrlDataError("no move in the trace moved (every segment has 0 J and 0 W peak)",
                           measurement.path)
    start, end = np.asarray(start_deg, float), np.asarray(end_deg, float)
    if duration is not None and not by_pose:
        near = [m for m in real if pose_distance(m, start, end) <= pose_tolerance_deg] or real
        chosen = min(near, key=lambda m: (round(abs(m.duration_s - duration), 3),
                                          pose_distance(m, start, end)))
        how = "duration"
    else:
        chosen, how = min(real, key=lambda m: pose_distance(m, start, end)), "pose"
    off = pose_distance(chosen, start, end)
    if off > pose_tolerance_deg:
        closest = min(real, key=lambda m: pose_distance(m, start, end))
        raise KrlDataError(
            f"no recorded move starts and ends at the poses compared (within {pose_tolerance_deg:g} deg): "
            f"the closest is {_label(closest)} ({closest.start_s:.3f}-{closest.end_s:.3f} s), whose ends "
            f"differ by up to {pose_distance(closest, start, end):.2f} deg; give --move N to compare with a "
            "move anyway", measurement.path)
    return chosen, how


def _label(move: MeasuredMove) -> str:
    return f"move {move.number}" if move.last_number is None else f"moves {move.number}+{move.last_number}"


def compare(measurement: Measurement, start_deg, end_deg, *, via_deg=None, duration: float | None = None,
            number: int | None = None, dynamics=None, by_pose: bool = False, motion=None,
            segments=None, pose_tolerance_deg: float = POSE_TOLERANCE_DEG) -> Comparison:
    """Simulate start -> via -> end and set it beside the matched measured move (:func:`pick_move`).

    ``motion`` None (or a polynomial): the thesis' polynomial through ``via_deg`` (default the
    midpoint, i.e. the plain PTP move) for ``duration`` [s] or, without it, for the matched
    move's measured duration. Another motion model (the controller's) runs the program's PTP
    ``segments`` [default: the move, or the via as ``PTP ... C_DIS`` then the move] and sets
    the duration itself. On the trace's own sample step; ``dynamics`` defaults to
    ``build_dynamics()``.
    """
    from ..motion.base import PolynomialMotion
    from ..motion.simulate import program_segments, simulate, simulate_motion
    from ..robot.dynamics import build_dynamics

    start, end = np.asarray(start_deg, float), np.asarray(end_deg, float)
    move, how = pick_move(measurement, start, end, number, duration, by_pose, pose_tolerance_deg)
    dyn = dynamics or build_dynamics()
    if motion is not None and not isinstance(motion, PolynomialMotion):
        program = segments if segments is not None else program_segments(end, via_deg)
        sim = simulate_motion(dyn, motion, start, program, step=measurement.signals.dt)
    else:
        sim_duration = duration if duration is not None else move.duration_s
        if not sim_duration > 0:
            raise KrlDataError(f"move {move.number} has no duration to simulate", measurement.path)
        sim = simulate(dyn, start, end, via_deg=via_deg, duration=sim_duration,
                       step=min(measurement.signals.dt, sim_duration))
    measured_j, friction_measured = measured_energies(measurement, move, dyn)
    errors = {}
    for model in ENERGY_MODELS:
        measured = measured_j[model]
        errors[model] = None if measured == 0 else (sim.energies[model] - measured) / abs(measured) * 100.0
    return Comparison(move, sim, how, errors, measured_j, friction_measured)


def measured_energies(measurement: Measurement, move: MeasuredMove, dyn) -> tuple[dict, float]:
    """The move's measured energies in every model (grid: the drive model on the measured state)
    and the model's friction law on the measured speeds [J]."""
    from ..motion.grid import grid_breakdown

    sig = measurement.signals
    part = slice(move.first, move.last + 1)
    qd = sig.qd[part]
    energies = dict(move.energy_j)  # the other models, from the measured power (measure())
    parts = grid_breakdown(dyn.desc, sig.tau[part], qd, sig.qdd[part], sig.dt, move.duration_s)
    energies["grid"] = parts.grid_j
    fric = getattr(dyn, "friction", None)
    return energies, 0.0 if fric is None else float(fric.power(qd).sum() * sig.dt)
