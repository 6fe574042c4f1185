"""Estimated duration of a PTP move when its flag gives no ``duration=``.

A synchronous PTP move: each axis on its own would run a ramp (triangular) or trapezoidal
speed profile with its speed limit x VEL % and its planning acceleration x ACC %; the
slowest axis sets the time for all of them.

The move the optimiser then sees is the via-point polynomial, whose original (midpoint) path
peaks at 15/8 x distance / t_e, faster than a trapezoid of the same time for long moves; so
the estimate is never below 15/8 x distance / speed limit (``polynomial_floor``), else the
original path itself would break the speed limit.
"""

from __future__ import annotations

import numpy as np

from ..robot.description import RobotDescription

POLY_PEAK = 15.0 / 8.0  # peak speed of the rest-to-rest quintic, in units of distance / time


def axis_times(distance_deg, speed_deg_s, acc_deg_s2) -> np.ndarray:
    """Rest-to-rest time (6,) [s] per axis for |distance| [deg] under a speed and accel limit."""
    d = np.abs(np.asarray(distance_deg, dtype=float))
    v = np.asarray(speed_deg_s, dtype=float)
    a = np.asarray(acc_deg_s2, dtype=float)
    ramp = 2.0 * np.sqrt(d / a)  # never reaches v: triangular profile
    trapezoid = d / v + v / a
    return np.where(d < v * v / a, ramp, trapezoid)


def estimate_duration(
    desc: RobotDescription,
    start_deg,
    end_deg,
    vel_percent: float = 100.0,
    acc_percent: float = 100.0,
    polynomial_floor: bool = True,
) -> float:
    """Duration [s] of the synchronous PTP move start -> end (controller degrees)."""
    if not (0 < vel_percent <= 100 and 0 < acc_percent <= 100):
        raise ValueError(f"VEL and ACC must be in (0, 100] %, got {vel_percent}, {acc_percent}")
    distance = np.asarray(end_deg, dtype=float) - np.asarray(start_deg, dtype=float)
    speed = desc.speed_deg_s * vel_percent / 100.0
    times = axis_times(distance, speed, desc.planning_acceleration_deg_s2 * acc_percent / 100.0)
    if polynomial_floor:
        times = np.maximum(times, POLY_PEAK * np.abs(distance) / speed)
    return float(times.max())
