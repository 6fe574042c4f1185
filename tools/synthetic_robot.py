"""A synthetic "other robot" for the calibration tests and samples: NOT krlopt's controller model.

SYNTHETIC. It stands in for a real robot and its KR C (issue #22 item 5): krlopt's calibration is
tested against it, so its controller is built differently on purpose, and the tests measure the
calibration's error, not a round trip of the same code. It lives in ``tools/`` (beside the other
re-runnable tools; not in the installed package, and krlopt never imports it): the tests import
it as ``tools.synthetic_robot`` and ``samples/traces/make_calibration_traces.py`` runs it.

What is the same as the real arm: the mechanics (kinematics and rigid-body dynamics of the base
description, krlopt's RNEA) and the machine data (axis speeds). What differs from
:class:`krlopt.motion.controller.ControllerMotion` (its constants also unlike the KR 210 default):

- **profile**: its own synchronous S-curve (one path parameter; the jerk phases are sin^2 ramps
  of the acceleration, not constant jerk), jerk ``jerk_scale`` x the machine data;
- **accelerations**: per axis ``min(cap_i, (share_g tau_max_i - |tau_hold_i|) / (M_ii + J_i))``
  with the share per axis GROUP (main axes / wrist), the rotor inertia J_i at the output, the
  headroom taken as the least over the motion's start, middle and end pose; scaled with VEL
  (the wrist about with VEL^2 up to its cap, domain.md section 10 rule 3) and non-linearly with
  ACC (rule 4);
- **blend**: a polynomial blend, not a superposition: from the switch point to the first motion's
  planned end a quintic per axis joins the first motion's state (position, speed, acceleration)
  to the next motion's, which starts from the via at the switch time; the switch at C_DIS /
  C_PTP as programmed, never before ``blend_not_before`` of the motion;
- **setpoint filter**: a moving average followed by a first-order lag (no pure form);
- **torques**: rigid body + rotor inertia + joint friction with a Stribeck term;
- **noise**: angles and torques, a fixed seed.

Output: :class:`Recording` (t, q_deg, tau_nm at 4 ms) and :func:`write_csv` in the CSV
``krlopt measure`` reads (``time_s,a1..a6,tau1..tau6``); :func:`write_kuka_trace` writes
KUKA.Trace with engineer trace's writer when it is present.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

STEP = 0.004  # s: the recording's period (NextGenDrive, RSI)
FINE = 0.001  # s: the simulator's own grid


@dataclass(frozen=True)
class Move:
    """One PTP motion of a program: target [deg], VEL/ACC [%], blend (mode "none"/"cdis"/"cptp",
    value mm or %) and a dwell [s] after it (only after an exact stop)."""

    target_deg: np.ndarray
    vel_percent: float = 100.0
    acc_percent: float = 100.0
    blend: tuple[str, float] = ("none", 0.0)
    dwell_s: float = 0.4


@dataclass(frozen=True)
class RobotConstants:
    """The other robot's controller and friction (unlike the KR 210 default on purpose)."""

    share_main: float = 0.56  # share of tau_max for acceleration, A1-A3
    share_wrist: float = 0.5  # A4-A6
    cap_deg_s2: tuple = (250.0, 200.0, 300.0, 330.0, 300.0, 520.0)  # per axis at ACC/VEL 100 %
    rotor_kgm2: tuple = (4.0, 4.0, 2.5, 0.35, 0.3, 0.12)  # rotor inertia seen at the output
    jerk_scale: float = 1.0  # x $AXIS_JERK (the machine data; the ramps are sin^2, not linear)
    wrist_vel_knee: float = 0.6  # the wrist's acceleration grows with (VEL/knee)^2 below the knee
    acc_exponent: tuple = (0.9, 0.9, 0.9, 0.6, 0.6, 0.6)  # acceleration ~ (ACC/100)^e
    blend_not_before: float = 0.35
    filter_ma_s: float = 0.12  # moving average ...
    filter_lag_s: float = 0.03  # ... then a first-order lag (time constant)
    coulomb_nm: tuple = (150.0, 190.0, 120.0, 32.0, 24.0, 13.0)
    viscous_nms: tuple = (75.0, 105.0, 62.0, 11.0, 8.0, 4.0)
    static_nm: tuple = (45.0, 55.0, 35.0, 10.0, 8.0, 4.0)  # Stribeck excess
    stribeck_rad_s: float = 0.06
    angle_noise_deg: float = 0.002
    torque_noise_nm: float = 1.5
    torque_noise_rel: float = 0.01
    seed: int = 22


@dataclass
class Recording:
    """What the robot recorded: times (N,) [s], axis angles and gear torques (N, 6)."""

    t: np.ndarray
    q_deg: np.ndarray
    tau_nm: np.ndarray
    clean_q_deg: np.ndarray = field(repr=False, default=None)  # without noise
    clean_tau_nm: np.ndarray = field(repr=False, default=None)
    moves: list = field(default_factory=list)  # per exact-stop run: (t_start, t_standstill) [s]


class SyntheticRobot:
    """The other robot: ``run(start, moves)`` -> :class:`Recording`; ``program(start, moves)`` ->
    (duration to standstill [s], dc-bus energy [J]) of one program without noise."""

    def __init__(self, desc=None, constants: RobotConstants | None = None, payload=None):
        from krlopt.robot.dynamics import build_dynamics

        self.c = constants or RobotConstants()
        self.dyn = build_dynamics(desc, payload=payload, friction=False)
        self.desc = self.dyn.desc
        self.speed = np.asarray(self.desc.speed_deg_s, float)
        self.jerk = np.asarray(self.desc.raw["motion"]["jerk_deg_s3"], float) * self.c.jerk_scale
        self._data = self.dyn.model.createData()

    # ---- the planner
    def accelerations(self, q0, q1, vel, acc) -> np.ndarray:
        c = self.c
        poses = np.radians(np.array([q0, 0.5 * (q0 + q1), q1]))
        hold = np.abs(self.dyn.gravity(poses))
        theta = np.radians(self.desc.offset_deg) + self.desc.sign * poses
        diag = np.array([np.diag(pin.crba(self.dyn.model, self._data, th)) for th in theta])
        share = np.array([c.share_main] * 3 + [c.share_wrist] * 3)
        head = np.maximum(share * self.desc.torque_nm - hold, 0.1 * share * self.desc.torque_nm)
        a = np.degrees(head / (diag + np.asarray(c.rotor_kgm2))).min(axis=0)
        a = np.minimum(a, c.cap_deg_s2)
        v = vel / 100.0
        a[3:] *= min(1.0, (v / c.wrist_vel_knee) ** 2)
        return a * (acc / 100.0) ** np.asarray(c.acc_exponent)

    def _profile(self, dist, vmax, amax, jmax):
        """Path parameter s(t) on the fine grid for a rest-to-rest synchronous motion."""
        moving = dist > 1e-9
        if not moving.any():
            return np.zeros(1)
        v = float(np.min(vmax[moving] / dist[moving]))
        a = float(np.min(amax[moving] / dist[moving]))
        j = float(np.min(jmax[moving] / dist[moving]))

        def accel_time(vp):
            return vp / a + a / j if vp * j >= a * a else 2.0 * np.sqrt(vp / j)

        if v * accel_time(v) > 1.0:  # the cruise speed is not reached
            lo, hi = 0.0, v
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if mid * accel_time(mid) < 1.0 else (lo, mid)
            v = lo
        ta = accel_time(v)
        ap = min(a, np.sqrt(v * j))
        tj = ap / j
        tc = max((1.0 - v * ta) / v, 0.0)
        total = 2 * ta + tc
        t = np.arange(0.0, total + FINE, FINE)

        def ramp_acc(x):  # acceleration of one speed-up phase of length ta at local time x
            up = ap * np.sin(np.pi / 2 * np.clip(x / tj, 0, 1)) ** 2
            down = ap * np.sin(np.pi / 2 * np.clip((ta - x) / tj, 0, 1)) ** 2
            return np.where(x < 0, 0.0, np.where(x > ta, 0.0, np.minimum(up, down)))

        acc = ramp_acc(t) - ramp_acc(t - ta - tc)
        vel = np.concatenate(([0.0], np.cumsum(0.5 * (acc[1:] + acc[:-1]) * FINE)))
        s = np.concatenate(([0.0], np.cumsum(0.5 * (vel[1:] + vel[:-1]) * FINE)))
        return s / s[-1]

    def _switch(self, path, t0, dur, target, blend):
        """Index on the fine grid (absolute) where the blend starts, on the motion's own path."""
        from krlopt.robot.kinematics import tcp_positions

        mode, value = blend
        n0 = int(round(t0 / FINE))
        first = n0 + int(np.ceil(self.c.blend_not_before * dur / FINE))
        last = n0 + int(round(dur / FINE))
        idx = np.arange(first, last + 1, 5)
        q = path[idx]
        if mode == "cdis":
            pos = tcp_positions(self.desc, np.vstack((q, target[None])))
            dist = np.linalg.norm(pos[:-1] - pos[-1], axis=1)
            thr = value
        elif mode == "cptp":
            lead = int(np.argmax(np.abs(target - path[n0]) / self.speed))
            dist = np.abs(q[:, lead] - target[lead])
            thr = value / 100.0 * 90.0
        else:
            raise ValueError(f"blend {mode!r} is not simulated")
        below = np.flatnonzero(dist < thr)
        return int(idx[below[0]]) if below.size else last

    def setpoints(self, start, moves):
        """Planned setpoint (fine grid) and the (start, planned end) index of every exact-stop run."""
        start = np.asarray(start, float)
        pad = int(round((self.c.filter_ma_s + 12 * self.c.filter_lag_s + 0.2) / FINE))
        path = np.repeat(start[None], int(round(0.3 / FINE)), axis=0)
        cur = start
        runs, run_start = [], len(path)
        blend_from = None  # (index where the blend window starts, index where it ends)
        blend_limit = np.zeros(6)  # the speeds of the motion blended from
        for n, mv in enumerate(moves):
            target = np.asarray(mv.target_deg, float)
            d = target - cur
            amax = self.accelerations(cur, target, mv.vel_percent, mv.acc_percent)
            s = self._profile(np.abs(d), self.speed * mv.vel_percent / 100.0, amax, self.jerk)
            own = cur[None] + s[:, None] * d[None]
            limit = self.speed * mv.vel_percent / 100.0
            delay = 0
            while True:  # a blend whose quintic would exceed an axis speed starts the next motion later
                begin = len(path) if blend_from is None else blend_from[0] + delay
                need = begin + len(own) + pad
                if len(path) < need:
                    path = np.vstack((path, np.repeat(path[-1][None], need - len(path), axis=0)))
                new = np.vstack((np.repeat(cur[None], begin, axis=0), own,
                                 np.repeat(target[None], len(path) - begin - len(own), axis=0)))
                if blend_from is None:
                    path = np.vstack((path[:begin], new[begin:]))
                    break
                a, b = blend_from[0], blend_from[1] + delay  # the quintic: old state at a, new state at b
                joint = _quintic(path, new, a, b)
                fastest = np.abs(np.diff(joint, axis=0)).max(axis=0) / FINE
                if np.all(fastest <= np.maximum(limit, blend_limit)) or delay > 1000:
                    path = np.vstack((path[:a], joint, new[b + 1:]))
                    break
                delay += 5
            end = begin + len(own) - 1
            last = n == len(moves) - 1
            if mv.blend[0] != "none" and not last:
                ts = self._switch(new, begin * FINE, (len(own) - 1) * FINE, target, mv.blend)
                blend_from = (ts, end)
                blend_limit = limit
            else:
                blend_from = None
                runs.append((run_start, end))
                dwell = int(round(mv.dwell_s / FINE))
                path = path[:end + 1]
                path = np.vstack((path, np.repeat(target[None], dwell + (pad if last else 0), axis=0)))
                run_start = len(path)
            cur = target
        return path, runs

    def _filter(self, path):
        from scipy.signal import lfilter

        n = max(int(round(self.c.filter_ma_s / FINE)), 1)
        padded = np.vstack((np.repeat(path[:1], n, axis=0), path))
        c = np.cumsum(padded, axis=0)
        ma = (c[n:] - c[:-n]) / n
        alpha = np.exp(-FINE / self.c.filter_lag_s)
        zi = (alpha * ma[0])[None, :]
        out, _ = lfilter([1 - alpha], [1, -alpha], ma, axis=0, zi=zi)
        return out

    def torques(self, q_deg, qd_deg, qdd_deg) -> np.ndarray:
        """Gear torques (N, 6) [Nm] the robot reports: rigid body + rotor + friction (Stribeck)."""
        c = self.c
        q, qd, qdd = np.radians(q_deg), np.radians(qd_deg), np.radians(qdd_deg)
        tau = self.dyn.torques(q, qd, qdd) + np.asarray(c.rotor_kgm2) * qdd
        sign = np.tanh(qd / 0.01)
        stribeck = np.asarray(c.static_nm) * np.exp(-(qd / c.stribeck_rad_s) ** 2)
        fric = (np.asarray(c.coulomb_nm) + stribeck) * sign
        return tau + fric + np.asarray(c.viscous_nms) * qd

    def _clean(self, start, moves):
        path, runs = self.setpoints(start, moves)
        q = self._filter(path)
        qd = np.gradient(q, FINE, axis=0)
        qdd = np.gradient(qd, FINE, axis=0)
        k = int(round(STEP / FINE))
        sl = slice(0, None, k)
        t = np.arange(len(q))[sl] * FINE
        tau = self.torques(q[sl], qd[sl], qdd[sl])
        times = []
        ends = [a for a, _ in runs[1:]] + [len(q)]
        for (a, b), stop in zip(runs, ends, strict=True):  # standstill: all axes within 0.01 deg
            target = path[b]
            off = np.flatnonzero(np.abs(q[a:stop] - target).max(axis=1) > 0.01)
            times.append((a * FINE, (a + (off[-1] + 1 if off.size else 0)) * FINE))
        return t, q[sl], qd[sl], tau, times

    def run(self, start, moves, noise: bool = True) -> Recording:
        """Record the program ``moves`` from rest at ``start``: 4 ms samples with noise."""
        t, q, _, tau, times = self._clean(start, moves)
        rec = Recording(t, q.copy(), tau.copy(), q, tau, times)
        if noise:
            rng = np.random.default_rng(self.c.seed)
            rec.q_deg = q + rng.normal(0.0, self.c.angle_noise_deg, q.shape)
            rec.tau_nm = tau + rng.normal(0.0, 1.0, tau.shape) * (self.c.torque_noise_nm
                                                                   + self.c.torque_noise_rel * np.abs(tau))
        return rec

    def program(self, start, moves) -> tuple[float, float]:
        """One exact-stop-terminated program: duration start to standstill [s] and the dc-bus energy
        [J] (the summed power where positive, E = sum P dt over the 4 ms samples)."""
        t, q, qd, tau, times = self._clean(start, moves)
        power = (tau * np.radians(qd)).sum(axis=1)
        first, last = times[0][0], times[-1][1]
        inside = (t >= first - 1e-9) & (t <= last + 1e-9)
        energy = float(np.maximum(power[inside], 0.0).sum() * STEP)
        return last - first, energy


def _state(path, k):
    """Position, speed and acceleration of a fine-grid path at sample k (central differences)."""
    k = min(max(k, 1), len(path) - 2)
    speed = (path[k + 1] - path[k - 1]) / (2 * FINE)
    return path[k], speed, (path[k + 1] - 2 * path[k] + path[k - 1]) / FINE ** 2


def _quintic(old, new, a, b):
    """Samples a..b of the quintic per axis joining old's state at a to new's state at b."""
    (p0, v0, a0), (p1, v1, a1) = _state(old, a), _state(new, b)
    T = (b - a) * FINE
    tau = np.arange(b - a + 1)[:, None] * FINE
    c3 = (20 * (p1 - p0) - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T ** 2) / (2 * T ** 3)
    c4 = (30 * (p0 - p1) + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T ** 2) / (2 * T ** 4)
    c5 = (12 * (p1 - p0) - (6 * v1 + 6 * v0) * T - (a0 - a1) * T ** 2) / (2 * T ** 5)
    return p0 + v0 * tau + a0 / 2 * tau ** 2 + c3 * tau ** 3 + c4 * tau ** 4 + c5 * tau ** 5


def write_csv(path, rec: Recording) -> None:
    """The recording as ``time_s,a1..a6,tau1..tau6`` (what ``krlopt measure`` reads)."""
    from krlopt.emit.write import write_atomic

    head = "time_s," + ",".join(f"a{i}" for i in range(1, 7)) + "," + ",".join(f"tau{i}" for i in range(1, 7))
    rows = [head]
    for k in range(len(rec.t)):
        rows.append(f"{rec.t[k]:.3f}," + ",".join(f"{v:.4f}" for v in rec.q_deg[k]) + ","
                    + ",".join(f"{v:.2f}" for v in rec.tau_nm[k]))
    write_atomic(path, ("\n".join(rows) + "\n").encode())


def write_kuka_trace(prefix, rec: Recording, robot_type: str = "#KR210R2700-2 C4") -> bool:
    """The recording as KUKA.Trace (engineer trace's writer, interface I3); False without it."""
    try:
        from krlopt.measure.trace_writer import write_trace
    except ImportError:
        return False
    write_trace(prefix, rec.t, rec.q_deg, tau_nm=rec.tau_nm, robot_type=robot_type)
    return True
