"""Make the synthetic sample traces in this folder (run: python samples/traces/make_traces.py).

SYNTHETIC: the angles and torques come from krlopt's own model (6th-order via-point
trajectory + rigid-body inverse dynamics with weight compensation, CAD data set, no payload),
with sensor noise added; nothing here was recorded on a robot. The sequence is the end of the
thesis program Kleben-Seitenwand: at rest on the last process point, the PTP move to HOME in
1.2 s (the thesis move), a pause at HOME, HOME -> pre-position (duration estimated from the
axis limits, rounded to the 4 ms grid), a pause. ``thesis_initial`` uses the plain PTP move
(via at the midpoint), ``thesis_adjusted`` the thesis' adjusted via point (domain.md section 5).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from krlopt.motion.duration import estimate_duration
from krlopt.motion.simulate import simulate
from krlopt.robot.dynamics import build_dynamics

STEP = 0.004  # s, the RSI cycle of a KR C5
SEED = 2023
ANGLE_NOISE_DEG = 1e-3
TORQUE_NOISE_NM, TORQUE_NOISE_REL = 2.0, 0.01
LAST_POINT = np.array([-53.8, -70.34, 98.82, -69.87, -58.7, 55.7])
HOME = np.array([-7.61, -119.27, 88.49, 10.27, 32.41, -10.19])
PRE_POSITION = np.array([-14.83, -105.81, 136.16, -27.67, -33.44, 22.89])
_OPT = np.array([-25.0007, -96.0711, 98.82, 10.27, -47.7822, -10.19])  # thesis optimum, controller deg
ADJUSTED_VIA = np.concatenate([_OPT[:3], 0.5 * (_OPT[3:] + 0.5 * (LAST_POINT + HOME)[3:])])
IPOC0 = 1_000_000  # ms


def sequence(via_deg=None):
    """Times (N,) [s], angles (N, 6) [deg], torques (N, 6) [Nm] of the whole sequence, no noise."""
    dyn = build_dynamics()
    duration2 = round(estimate_duration(dyn.desc, HOME, PRE_POSITION) / STEP) * STEP
    plan = [(0.5, LAST_POINT, HOME, via_deg, 1.2), (0.8, HOME, PRE_POSITION, None, duration2)]
    q_parts, tau_parts = [], []
    for pause, start, end, via, duration in plan:
        n = int(round(pause / STEP))
        q_parts.append(np.tile(start, (n, 1)))
        tau_parts.append(np.tile(dyn.gravity(np.radians(start)[None, :])[0], (n, 1)))
        sim = simulate(dyn, start, end, via_deg=via, duration=duration, step=STEP)
        q_parts.append(sim.q[:-1])
        tau_parts.append(sim.tau[:-1])
    n = int(round(0.5 / STEP))
    q_parts.append(np.tile(PRE_POSITION, (n, 1)))
    tau_parts.append(np.tile(dyn.gravity(np.radians(PRE_POSITION)[None, :])[0], (n, 1)))
    q, tau = np.vstack(q_parts), np.vstack(tau_parts)
    return STEP * np.arange(len(q)), q, tau


def noisy(q, tau, seed=SEED):
    rng = np.random.default_rng(seed)
    q = q + rng.normal(0.0, ANGLE_NOISE_DEG, q.shape)
    tau = tau + rng.normal(0.0, 1.0, tau.shape) * (TORQUE_NOISE_NM + TORQUE_NOISE_REL * np.abs(tau))
    return q, tau


def csv_text(t, q, tau) -> str:
    header = ",".join(["time_s", *[f"a{i}" for i in range(1, 7)], *[f"tau{i}" for i in range(1, 7)]])
    rows = [header] + [",".join([f"{t[k]:.3f}", *(f"{v:.4f}" for v in q[k]), *(f"{v:.2f}" for v in tau[k])])
                       for k in range(len(t))]
    return "\n".join(rows) + "\n"


def rsi_text(t, q, tau) -> str:
    lines = []
    for k in range(len(t)):
        axes = " ".join(f'A{i + 1}="{v:.4f}"' for i, v in enumerate(q[k]))
        torques = " ".join(f'A{i + 1}="{v:.2f}"' for i, v in enumerate(tau[k]))
        lines.append(f'<Rob Type="KUKA"><AIPos {axes}/><Torque {torques}/><Delay D="0"/>'
                     f"<IPOC>{IPOC0 + int(round(t[k] * 1000))}</IPOC></Rob>")
    return "\n".join(lines) + "\n"


def make(folder: Path) -> list[Path]:
    """Write the sample files into ``folder``; returns their paths."""
    written = []
    runs = (("thesis_initial", None, ("csv", "rsi")), ("thesis_adjusted", ADJUSTED_VIA, ("csv",)))
    for name, via, formats in runs:
        t, q, tau = sequence(via)
        q, tau = noisy(q, tau)
        for fmt in formats:
            path = folder / (f"{name}.csv" if fmt == "csv" else f"{name}_rsi.log")
            path.write_text(csv_text(t, q, tau) if fmt == "csv" else rsi_text(t, q, tau), newline="\n")
            written.append(path)
    return written


if __name__ == "__main__":
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent
    for p in make(out):
        print(p)
