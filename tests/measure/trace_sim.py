"""A stand-in controller for KUKA.Trace tests (numpy only, not krlopt's motion models).

Each PTP motion is a synchronous rest-to-rest move with a sin^2 acceleration ramp; the drive
starts 20-80 ms after the motion event's TIME and runs the plan over the override with a few
ms of scatter (domain.md section 10, rule 1). Torques follow a simple law; positions carry
encoder noise. The truth (start, end of every motion) comes back with the recording.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from krlopt.measure.trace import MotionInfo

HOME = np.array([0.0, -90.0, 90.0, 0.0, 45.0, 0.0])


@dataclass
class SimMove:
    target_deg: np.ndarray
    plan_s: float  # ENDTIME - TIME at 100 % override
    pause_s: float = 0.5
    line: int = 10
    point: str = "XP"
    vel_pct: float = 100.0


@dataclass
class SimRecording:
    t: np.ndarray
    q_deg: np.ndarray
    tau_nm: np.ndarray
    events: list[MotionInfo]
    true_start_s: list[float]
    true_end_s: list[float]


def profile(u: np.ndarray, ramp: float = 0.3) -> np.ndarray:
    """Normalised travel 0..1 over u in 0..1: sin^2-shaped acceleration over ``ramp`` of the time
    at each end, constant speed between (integrated numerically, exact at the ends)."""
    grid = np.linspace(0.0, 1.0, 4001)
    acc = np.where(grid < ramp, np.sin(np.pi * grid / ramp) ** 2, 0.0) \
        - np.where(grid > 1 - ramp, np.sin(np.pi * (1 - grid) / ramp) ** 2, 0.0)
    speed = np.concatenate([[0.0], np.cumsum((acc[1:] + acc[:-1]) / 2) * (grid[1] - grid[0])])
    travel = np.concatenate([[0.0], np.cumsum((speed[1:] + speed[:-1]) / 2) * (grid[1] - grid[0])])
    return np.interp(np.clip(u, 0, 1), grid, travel / travel[-1])


def simulate(moves: list[SimMove], override_pct: float = 100.0, seed: int = 1, step: float = 0.001,
             noise_deg: float = 3e-4, module: str = "CELL", start_deg=HOME,
             lead_s: float = 0.4) -> SimRecording:
    rng = np.random.default_rng(seed)
    here = np.asarray(start_deg, float)
    clock = lead_s
    plan = []
    for m in moves:
        delay = rng.uniform(0.02, 0.08)
        duration = m.plan_s * 100.0 / override_pct + rng.uniform(-0.01, 0.02)
        plan.append((clock, clock + delay, duration, here, np.asarray(m.target_deg, float), m))
        here = np.asarray(m.target_deg, float)
        clock = clock + delay + duration + m.pause_s
    t = np.arange(0.0, clock + 0.3, step)
    q = np.tile(np.asarray(start_deg, float), (len(t), 1))
    events, starts, ends = [], [], []
    for time_s, begin, duration, a, b, m in plan:
        u = (t - begin) / duration
        q = np.where((t >= begin)[:, None], a + (b - a) * profile(u)[:, None], q)
        events.append(MotionInfo(round(time_s, 3), "START", "PTP", module, module, m.line, m.point,
                                 end_time_s=round(time_s + m.plan_s, 3), blending="NONE",
                                 velocities_pct=(m.vel_pct,) * 6, accelerations_pct=(100.0,) * 6,
                                 point_coordinates=f"{{ a1 {b[0]:.3f} }}"))
        events.append(MotionInfo(round(begin + duration + 0.012, 3), "END", "PTP", module, module, m.line,
                                 m.point))
        starts.append(begin)
        ends.append(begin + duration)
    qd = np.gradient(q, step, axis=0)
    qdd = np.gradient(qd, step, axis=0)
    tau = 0.05 * qdd * np.array([8, 10, 4, 0.4, 0.4, 0.1]) + np.array([0, 800, 300, 10, 20, 2]) \
        * np.cos(np.radians(q)) + 0.5 * qd + rng.normal(0, 2.0, q.shape)
    q = q + rng.normal(0, noise_deg, q.shape)
    return SimRecording(t, q, tau, events, starts, ends)


MOVES = [
    SimMove(np.array([-40.0, -70.0, 100.0, 30.0, 20.0, 90.0]), 1.10, line=21, point="XP1"),
    SimMove(np.array([-40.0, -70.0, 100.0, 30.0, 20.0, 92.0]), 0.25, line=23, point="XP2", vel_pct=10),
    SimMove(np.array([35.0, -100.0, 120.0, -20.0, 60.0, -30.0]), 1.35, line=25, point="XP3"),
    SimMove(HOME, 0.95, line=27, point="XHOME"),
]
