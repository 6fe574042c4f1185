"""Estimated duration of a PTP move when its flag gives no ``duration=``.

A synchronous PTP move: each axis on its own would run a ramp (triangular) or trapezoidal
speed profile with its speed limit x VEL % and its planning acceleration x ACC %; the
slowest axis sets the time for all of them.
"""

from __future__ import annotations

import numpy as np

from ..robot.description import RobotDescription


def axis_times(distance_deg, speed_deg_s, acc_deg_s2) -> np.ndarray:
    """Rest-to-rest time (6,) [s] per axis for |distance| [deg] under a speed and accel limit."""
    d = np.abs(np.asarray(distance_deg, dtype=float))
    v = np.asarray(speed_deg_s, dtype=float)
    a = np.asarray(acc_deg_s2, dtype=float)
    ramp = 2.0 * np.sqrt(d / a)  # never reaches v: triangular profile
    trapezoid = d / v + v / a
    return np.where(d < v * v / a, ramp, trapezoid)


def estimate_duration(
    desc: RobotDescription, start_deg, end_deg, vel_percent: float = 100.0, acc_percent: float = 100.0
) -> float:
    """Duration [s] of the synchronous PTP move start -> end (controller degrees)."""
    if not (0 < vel_percent <= 100 and 0 < acc_percent <= 100):
        raise ValueError(f"VEL and ACC must be in (0, 100] %, got {vel_percent}, {acc_percent}")
    distance = np.asarray(end_deg, dtype=float) - np.asarray(start_deg, dtype=float)
    times = axis_times(
        distance,
        desc.speed_deg_s * vel_percent / 100.0,
        desc.planning_acceleration_deg_s2 * acc_percent / 100.0,
    )
    return float(times.max())
