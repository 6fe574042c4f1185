"""An independent synthetic recording (numpy only, no krlopt model) with known true energies.

Axis angles follow quintic rest-to-rest profiles (several moves separated by pauses); the
torques follow a simple analytic law tau = J*qdd + c*cos(q) + fv*qd + fc*tanh(qd/0.05).
True power and energies come from the analytic speeds on a fine grid (0.1 ms), so they do
not depend on the difference quotients or the filter under test.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

J = np.array([80.0, 120.0, 40.0, 3.0, 3.0, 1.0])  # kg m^2
C = np.array([0.0, 1500.0, 800.0, 20.0, 30.0, 5.0])  # Nm, gravity-like
FV = np.array([30.0, 40.0, 20.0, 5.0, 5.0, 2.0])  # Nm s/rad
FC = np.array([20.0, 30.0, 15.0, 3.0, 3.0, 1.0])  # Nm

HOME = np.array([0.0, -90.0, 90.0, 0.0, 0.0, 0.0])
# (target in degrees, duration s, pause after s)
PLAN = [
    (np.array([-53.8, -70.34, 98.82, -69.87, -58.7, 55.7]), 1.5, 0.6),
    (np.array([-7.61, -119.27, 88.49, 10.27, 32.41, -10.19]), 1.2, 0.5),
    (np.array([-60.0, -119.27, 140.0, -27.67, -33.44, 22.89]), 0.8, 0.7),
    (np.array([40.0, -130.0, 100.0, -27.67, -33.44, 22.89]), 1.0, 0.6),
]
LEAD_S = 0.5


@dataclass
class Truth:
    starts_s: np.ndarray  # (K,)
    ends_s: np.ndarray  # (K,)
    energy_j: list[dict[str, float]]  # per move, keyed by model name


def motion(t: np.ndarray):
    """Analytic angles [rad], speeds [rad/s], accelerations [rad/s^2] (N, 6) at times ``t``."""
    q = np.tile(np.radians(HOME), (len(t), 1))
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    start, here = LEAD_S, np.radians(HOME)
    for target_deg, duration, pause in PLAN:
        target = np.radians(target_deg)
        u = np.clip((t - start) / duration, 0.0, 1.0)[:, None]
        inside = ((t > start) & (t < start + duration))[:, None]
        step = target - here
        q = np.where(t[:, None] >= start, here + step * (10 * u**3 - 15 * u**4 + 6 * u**5), q)
        qd = np.where(inside, step * (30 * u**2 - 60 * u**3 + 30 * u**4) / duration, qd)
        qdd = np.where(inside, step * (60 * u - 180 * u**2 + 120 * u**3) / duration**2, qdd)
        start, here = start + duration + pause, target
    return q, qd, qdd


def torque(q, qd, qdd):
    return J * qdd + C * np.cos(q) + FV * qd + FC * np.tanh(qd / 0.05)


def total_time() -> float:
    return LEAD_S + sum(d + p for _, d, p in PLAN)


def truth(fine_dt: float = 1e-4) -> Truth:
    starts, ends, energies = [], [], []
    start = LEAD_S
    for _, duration, pause in PLAN:
        t = np.arange(start, start + duration + fine_dt / 2, fine_dt)
        q, qd, qdd = motion(t)
        power = torque(q, qd, qdd) * qd
        energies.append({
            "dc-bus": float(np.trapezoid(np.maximum(power.sum(axis=1), 0.0), t)),
            "per-axis": float(np.trapezoid(np.maximum(power, 0.0).sum(axis=1), t)),
            "regen": float(np.trapezoid(power.sum(axis=1), t)),
        })
        starts.append(start)
        ends.append(start + duration)
        start += duration + pause
    return Truth(np.array(starts), np.array(ends), energies)


def recording(dt: float = 0.004, seed: int = 7, angle_noise_deg: float = 1e-3,
              torque_noise_nm: float = 2.0, torque_noise_rel: float = 0.01):
    """Sampled times (N,), noisy angles [deg] (N, 6) and noisy torques [Nm] (N, 6)."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, total_time() + dt / 2, dt)
    q, qd, qdd = motion(t)
    tau = torque(q, qd, qdd)
    q_deg = np.degrees(q) + rng.normal(0.0, angle_noise_deg, q.shape)
    tau = tau + rng.normal(0.0, 1.0, tau.shape) * (torque_noise_nm + torque_noise_rel * np.abs(tau))
    return t, q_deg, tau


def write_csv(path, t, q_deg, tau, delimiter=","):
    header = delimiter.join(["time_s", *[f"a{i}" for i in range(1, 7)], *[f"tau{i}" for i in range(1, 7)]])
    rows = [header]
    for k in range(len(t)):
        fields = [f"{t[k]:.4f}", *(f"{v:.6f}" for v in q_deg[k]), *(f"{v:.4f}" for v in tau[k])]
        rows.append(delimiter.join(fields))
    path.write_text("\n".join(rows) + "\n")


def rsi_line(ipoc: int, q_deg, tau, torque_tag="Torque") -> str:
    axes = " ".join(f'A{i + 1}="{v:.6f}"' for i, v in enumerate(q_deg))
    torques = " ".join(f'A{i + 1}="{v:.4f}"' for i, v in enumerate(tau))
    return (f'<Rob Type="KUKA"><RIst X="0.0" Y="0.0" Z="0.0" A="0.0" B="0.0" C="0.0"/>'
            f'<AIPos {axes}/><{torque_tag} {torques}/><Delay D="0"/><IPOC>{ipoc}</IPOC></Rob>')


def write_rsi(path, t, q_deg, tau, ipoc0=123456000, torque_tag="Torque"):
    lines = [rsi_line(ipoc0 + int(round(tk * 1000)), q_deg[k], tau[k], torque_tag) for k, tk in enumerate(t)]
    path.write_text("\n".join(lines) + "\n")
