"""Identify the KR 210 R2700-2 joint friction from the thesis' measurements (re-runnable).

    python tools/calibrate_friction.py --motion polynomial|controller [--write]

Data (thesis table 7.2 and ch. 4, domain.md section 9): the gear-side energies measured on the
robot, 2553 J for the original move (last process point -> HOME) and 2254 J for the adjusted via
program, and the A1 torque: measured peak about 50 % above the thesis' own model's peak, which
the thesis puts down to gear friction ("Vernachlaessigung der Getriebereibung").

Model: per axis i a Coulomb and a viscous term scaled on the axis' own size (the published
torque limit tau_max,i and the datasheet speed w_max,i), so that one dimensionless number carries
the fit and the axes keep the proportions of their gears:

    F_c,i = c * tau_max,i,   F_v,i = r * c * tau_max,i / w_max,i

(r: viscous torque at rated speed as a multiple of the Coulomb torque). The two energies move
almost alike under c and under r (their sensitivities are nearly parallel: both grow with the
path length), so they cannot separate Coulomb from viscous friction: r is set (default 1, the
viscous torque at rated speed equals the Coulomb torque) and c alone is fitted to both energies
by least squares (dc-bus, friction on). A sweep over r shows how little the fit depends on it.
The A1 datum is a bound, not an equation: the thesis' "+50 %" is against its own model, which
drops the moment of link 2 on link 1 (domain.md section 4, error 3) and so puts A1's peak at
850 Nm where the right model has 3106 Nm; A1's friction at its peak speed must stay below half
the thesis model's peak (425 Nm). Two energies, one parameter: a calibration, not a validation.

--motion polynomial: the thesis' 6th-order polynomial, 1.2 s for both moves (domain.md
section 5). The via program really ran about 1.4 s (thesis 6.2), but its power curve reaches
the same near-zero value as the original's at t = 1.2 s (thesis ch. 7): the extra 0.2 s is a
low-power tail that the polynomial cannot represent, so both are calibrated at 1.2 s (stretching
the polynomial to 1.4 s would slow the whole move down and cut its rigid energy by 20 %).
--motion controller: the executed-motion model of krlopt.motion.controller (when it exists),
the via program with its CDIS 500 mm approximation, each move its own executed duration.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from krlopt.motion.base import Approximation, PolynomialMotion, PtpSegment  # noqa: E402
from krlopt.motion.energy import dc_bus  # noqa: E402
from krlopt.robot.dynamics import build_dynamics  # noqa: E402
from krlopt.robot.friction import Friction  # noqa: E402

START = np.array([-53.8, -70.34, 98.82, -69.87, -58.7, 55.7])
END = np.array([-7.61, -119.27, 88.49, 10.27, 32.41, -10.19])
MID = (START + END) / 2
THESIS_OPT = np.array([-25.0007, -96.0711, 8.8200 + 90, 10.2700, -47.7822, -10.1900])
ADJUSTED = np.concatenate([THESIS_OPT[:3], (THESIS_OPT[3:] + MID[3:]) / 2])  # the thesis' eq. 5.13
MEASURED_J = (2553.0, 2254.0)  # thesis table 7.2
A1_EXCESS = 0.5  # thesis ch. 4: measured A1 peak ~50 % above its model's
SIGN_SPEED = 0.01  # rad/s


def controller_available() -> bool:
    return importlib.util.find_spec("krlopt.motion.controller") is not None


def motion_model(name: str):
    if name == "polynomial":
        return PolynomialMotion(1.2)
    if not controller_available():
        raise SystemExit("krlopt.motion.controller does not exist yet: use --motion polynomial")
    import krlopt.motion.controller as ctl

    for attr in ("motion_model", "get_motion_model", "make_motion_model"):
        if hasattr(ctl, attr):
            return getattr(ctl, attr)("controller")
    for value in vars(ctl).values():
        if isinstance(value, type) and getattr(value, "name", None) == "controller" and hasattr(value, "run"):
            return value()
    raise SystemExit("krlopt.motion.controller has no motion model named 'controller'")


def moves(name: str):
    """(original, via program) as segment lists for the chosen motion model."""
    if name == "polynomial":
        return [PtpSegment(END)], [PtpSegment(ADJUSTED), PtpSegment(END)]
    return [PtpSegment(END)], [PtpSegment(ADJUSTED, approx=Approximation("cdis", 500.0)), PtpSegment(END)]


def sample(model, dyn, segments):
    m = model.run(dyn, START, segments)
    return np.deg2rad(m.q), np.deg2rad(m.qd), np.deg2rad(m.qdd), m.energy_dt_s, m.duration_s


def calibrate(motion: str = "polynomial", viscous_ratio: float = 1.0, model=None) -> dict:
    """The fit; ``model``: a motion model object to use instead of ``motion``'s default (the
    structural variants of tools/study_controller_model.py)."""
    rigid = build_dynamics(friction=False)
    desc = rigid.desc
    tau_max = np.asarray(desc.torque_nm, dtype=float)
    w_max = np.deg2rad(desc.speed_deg_s)
    model = motion_model(motion) if model is None else model
    states = [sample(model, rigid, seg) for seg in moves(motion)]
    rigid_tau = [rigid.torques(q, qd, qdd) for q, qd, qdd, _, _ in states]
    thesis = build_dynamics(model="thesis2023")
    q0, qd0, qdd0, _, _ = sample(PolynomialMotion(1.2), thesis, moves("polynomial")[0])
    a1_model_peak = float(np.abs(thesis.torques(q0, qd0, qdd0)[:, 0]).max())
    a1_friction_target = A1_EXCESS * a1_model_peak
    a1_speed = float(np.abs(states[0][1][:, 0]).max())

    def friction(c, r=viscous_ratio):
        return Friction(c * tau_max, r * c * tau_max / w_max, np.zeros(6), np.full(6, 0.05), SIGN_SPEED,
                        "tools/calibrate_friction.py")

    def energies(fr):  # friction after the RNEA (Dynamics.with_friction): no model build per trial
        wet = rigid.with_friction(fr)
        return np.array([dc_bus(wet.torques(q, qd, qdd) * qd, dt) for q, qd, qdd, dt, _ in states])

    def fit(r):
        def residuals(x):
            return (energies(friction(x[0], r)) - MEASURED_J) / MEASURED_J

        # c >= 0 (friction dissipates) and at most 10 % of the axis torque (the plausible range)
        return float(least_squares(residuals, x0=[0.005], bounds=([0.0], [0.1])).x[0])

    c = fit(viscous_ratio)
    fr = friction(c)
    e_fric = energies(fr)
    e_rigid = energies(friction(0.0))
    sweep = {}
    for r in (0.0, 0.5, 1.0, 2.0):
        cr = fit(r)
        er = energies(friction(cr, r))
        sweep[str(r)] = {"c": round(cr, 5),
                         "residual_pct": (100 * (er - MEASURED_J) / MEASURED_J).round(2).tolist(),
                         "saving_pct": round(float(100 * (er[0] - er[1]) / er[0]), 2)}
    friction_share = []
    for _, qd, _, dt, _ in states:
        friction_share.append(float(fr.power(qd).sum() * dt))
    saving = 100 * (e_fric[0] - e_fric[1]) / e_fric[0]
    return {
        "motion": motion,
        "durations_s": [s[4] for s in states],
        "c": round(c, 5), "viscous_ratio": viscous_ratio,
        "coulomb_nm": np.round(fr.coulomb_nm, 1).tolist(),
        "viscous_nms": np.round(fr.viscous_nms, 2).tolist(),
        "rigid_j": e_rigid.round(1).tolist(),
        "model_j": e_fric.round(1).tolist(),
        "measured_j": list(MEASURED_J),
        "residual_pct": (100 * (e_fric - MEASURED_J) / MEASURED_J).round(2).tolist(),
        "saving_pct": round(float(saving), 2),
        "saving_measured_pct": round(100 * (MEASURED_J[0] - MEASURED_J[1]) / MEASURED_J[0], 2),
        "friction_dissipated_j": np.round(friction_share, 1).tolist(),
        "a1_friction_at_peak_nm": round(float(fr.torque(np.array([[a1_speed] + [0.0] * 5]))[0, 0]), 1),
        "a1_friction_bound_nm": round(a1_friction_target, 1),
        "a1_within_bound": bool(fr.torque(np.array([[a1_speed] + [0.0] * 5]))[0, 0] <= a1_friction_target),
        "a1_thesis_model_peak_nm": round(a1_model_peak, 1),
        "a1_rigid_peak_nm": round(float(np.abs(rigid_tau[0][:, 0]).max()), 1),
        "a1_peak_speed_rad_s": round(a1_speed, 3),
        "coulomb_share_of_tau_max": (np.round(fr.coulomb_nm / tau_max, 4)).tolist(),
        "sweep_viscous_ratio": sweep,
        "friction_at_w_max_share": (np.round((fr.coulomb_nm + fr.viscous_nms * w_max) / tau_max, 4)).tolist(),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--motion", choices=("polynomial", "controller"),
                    default="controller" if controller_available() else "polynomial")
    ap.add_argument("--viscous-ratio", type=float, default=1.0,
                    help="viscous torque at rated speed / Coulomb torque (two energies cannot identify it)")
    args = ap.parse_args(argv)
    result = calibrate(args.motion, args.viscous_ratio)
    print(json.dumps(result, indent=2))
    print("\n[friction] for robots/kr210-r2700-2.toml:")
    print(f"coulomb_nm = {result['coulomb_nm']}")
    print(f"viscous_nms = {result['viscous_nms']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
