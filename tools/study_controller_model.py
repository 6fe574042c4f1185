"""Which structure of the executed-motion model explains the thesis' measurements (re-runnable).

    python tools/study_controller_model.py [--quick]
    python tools/study_controller_model.py --variants [NAME ...]

``--variants`` re-calibrates the robot description's controller variants ([[motion.variant]],
docs/motion-variants.md) on the measured original, checks each against the membership rule and
prints the toml lines of their constants (acc_torque_share, thesis_timing_power_share,
friction_scale).

For each structural variant of :class:`krlopt.motion.controller.ControllerMotion` (setpoint
filter form and length, blend scheme, switch rule) the one free constant ``acc_torque_share`` is
re-calibrated on the thesis original (last process point -> HOME, exact stop) taking its
measured 1.20 s; then, untuned, it prints: the adjusted via program's extra time (measured
+0.2 s, issue: 0.12-0.28 s), both programs' rigid dc-bus energies (measured gear-side WITH
friction: 2553 / 2254 J), the saving (measured 11.7 %), the joint-friction fit of
tools/calibrate_friction.py on that variant (c and its residuals) and the peak accelerations.
A last block checks the accelerations against the thesis polynomial's and the synchronisation.

The choice, stated on physical grounds BEFORE the table was looked at (domain.md section 8):

* blend = SUPERPOSITION of the two synchronous rest-to-rest PTP profiles, the next one starting
  at the switch time. KUKA documents PTP as synchronous (all axes start, change phase and stop
  together) and says that only the start and end of a blend can be influenced, and that a blend
  never starts before the middle of the motion. Superposition keeps both motions the
  synchronous profiles the advance run planned, and the "not before the middle" rule is what a
  superposition needs: from the middle on the first motion is braking, so the summed speeds
  stay within the limits. A time-optimal replan from the moving state is neither synchronous
  nor in need of that rule.
* filter = a MOVING AVERAGE of the machine datum's length (216 ms): ``$DEF_FLT_PTP`` is given as
  a length in ms and is documented to lengthen a stop-to-stop move (a moving average lengthens
  it by exactly its length and keeps the planned speed and acceleration bounds).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tools"))

import calibrate_friction as cf  # noqa: E402

from krlopt.motion.base import Approximation, PolynomialMotion, PtpSegment  # noqa: E402
from krlopt.motion.controller import ControllerMotion, motion_parameters, power_timed_duration  # noqa: E402
from krlopt.motion.energy import dc_bus  # noqa: E402
from krlopt.motion.variants import motion_variants  # noqa: E402
from krlopt.robot.dynamics import build_dynamics  # noqa: E402
from krlopt.robot.friction import load_friction  # noqa: E402

START, HOME, ADJUSTED = cf.START, cf.END, cf.ADJUSTED
MEASURED = np.array(cf.MEASURED_J)
MEASURED_DT = 0.2

INF = float("inf")
WRIST = [INF, INF, INF, 260.0, 260.0, 400.0]  # the [planning] estimates of the wrist, main axes free
THRESHOLD = "timed_at_power_share"  # not a model key: how the study times a move (None: standstill)
SP, RP = {"blend": "superpose"}, {"blend": "replan"}
NONE, FIRST, SECOND = ({"setpoint_filter": k} for k in ("none", "first_order", "second_order"))

# (label, [motion] overrides of the structure; the filter is a 216 ms moving average unless said)
STRUCTURES = [
    ("replan, MA 216 ms (the first model)", RP),
    ("replan, MA 108 ms", {**RP, "setpoint_filter_s": 0.108}),
    ("replan, first order 216 ms, tol 0.01 deg", {**RP, **FIRST}),
    ("replan, second order 216 ms, tol 0.01 deg", {**RP, **SECOND}),
    ("replan, no filter", {**RP, **NONE}),
    ("superpose, MA 216 ms (CHOSEN)", SP),
    ("superpose, MA 108 ms", {**SP, "setpoint_filter_s": 0.108}),
    ("superpose, first order 216 ms, tol 0.01 deg", {**SP, **FIRST}),
    ("superpose, second order 216 ms, tol 0.01 deg", {**SP, **SECOND}),
    ("superpose, no filter", {**SP, **NONE}),
    ("superpose, MA 216, C_DIS only (no half rule)", {**SP, "blend_not_before": 0.0}),
    ("superpose, MA 216, + rotor inertia J/i^2", {**SP, "acceleration": "torque_rotor"}),
    ("superpose, MA 216, constant [planning] acc.", {**SP, "acceleration": "planning"}),
    ("superpose, no filter, constant [planning] acc.", {**SP, **NONE, "acceleration": "planning"}),
    ("superpose, MA 216, wrist capped at [planning]", {**SP, "acceleration_cap_deg_s2": WRIST}),
    ("superpose, MA 216, directional torque headroom", {**SP, "acceleration": "torque_directional"}),
]
# how the measured 1.20 s is read: to standstill, or as the thesis timed it (6.2: between the
# crossings of a low summed-power threshold; the share is not published)
TIMINGS = [("to standstill", None), ("timed at 6 % power", 0.06)]
VARIANTS = [(f"{label} | {tname}", {**over, THRESHOLD: thr}) for tname, thr in TIMINGS
            for label, over in STRUCTURES]


def variant(desc, overrides: dict) -> ControllerMotion:
    over = {"blend": "superpose", "setpoint_filter": "moving_average", "setpoint_filter_s": 0.216,
            "acceleration": "torque", "blend_not_before": 0.5}  # the structure, explicit
    over.update({k: v for k, v in overrides.items() if k != THRESHOLD})
    raw = {**desc.raw, "motion": {**desc.raw["motion"], **over}}
    model = ControllerMotion(motion_parameters(dataclasses.replace(desc, raw=raw)))
    object.__setattr__(model, "_threshold", overrides.get(THRESHOLD))  # the study's timing only
    return model


def timed(dyn, model, run) -> float:
    """The move's duration: to standstill, or (the thesis' data processing, 6.2) between the
    first and last crossing of a low threshold by the summed mechanical power |sum P_i|."""
    share = getattr(model, "_threshold", None)
    if share is None:
        return run.duration_s
    return power_timed_duration(dyn, run, share)


def calibrated(dyn, model: ControllerMotion, step: float = 0.001) -> ControllerMotion:
    """The model with acc_torque_share the root of 'original move = 1.20 s'."""
    def excess(k):
        m = ControllerMotion(dataclasses.replace(model.params, acc_torque_share=k))
        object.__setattr__(m, "_threshold", getattr(model, "_threshold", None))
        return timed(dyn, m, m.run(dyn, START, [PtpSegment(HOME)], step=step)) - 1.2

    if excess(1.0) > 0:  # even the full torque cannot make 1.20 s: the filter alone takes longer
        return None
    k = brentq(excess, 0.05, 1.0, xtol=1e-5)
    out = ControllerMotion(dataclasses.replace(model.params, acc_torque_share=round(k, 4)))
    object.__setattr__(out, "_threshold", getattr(model, "_threshold", None))
    return out


def figures(dyn, model, friction=True) -> dict:
    orig = model.run(dyn, START, [PtpSegment(HOME)])
    via = model.run(dyn, START, [PtpSegment(ADJUSTED, approx=Approximation("cdis", 500.0)), PtpSegment(HOME)])
    out = {"k": model.params.acc_torque_share, "t0": orig.duration_s,
           "dt": timed(dyn, model, via) - timed(dyn, model, orig),
           "a2_peak": float(np.abs(orig.qd[:, 1]).max()),
           "acc_peak": np.abs(orig.qdd).max(axis=0)}
    if friction:
        fit = cf.calibrate("controller", model=model)
        out.update(rigid=np.array(fit["rigid_j"]), fitted=np.array(fit["model_j"]), c=fit["c"],
                   residual=np.array(fit["residual_pct"]), saving_fit=fit["saving_pct"])
        out["saving_rigid"] = 100 * (1 - out["rigid"][1] / out["rigid"][0])
    return out


def thesis_phases(run) -> tuple[np.ndarray, np.ndarray]:
    """Per-axis peak acceleration along the thesis move's direction (speeding up) and against
    it (braking), from the positions as the thesis processed its measurements (3.2)."""
    from scipy.signal import butter, filtfilt

    t = np.arange(0.0, run.t[-1], 0.004)
    q = np.array([np.interp(t, run.t, run.q[:, i]) for i in range(6)]).T
    b, a = butter(2, 10.0 / 125.0)
    qdd = filtfilt(b, a, (q[2:] - 2 * q[1:-1] + q[:-2]) / 0.004 ** 2, axis=0) * np.sign(HOME - START)
    return qdd.max(axis=0), (-qdd).max(axis=0)


def row(label, f) -> str:
    return (f"{label:72s} {f['k']:6.4f} {f['dt']:+6.3f} {f['rigid'][0]:7.1f} {f['rigid'][1]:7.1f} "
            f"{f['saving_rigid']:5.1f} {f['c']:7.5f} {f['residual'][0]:+6.1f} {f['residual'][1]:+6.1f} "
            f"{f['saving_fit']:5.1f} {f['a2_peak']:5.1f}")


# ------------------------------------------------ the controller variants of the description

# The membership rule (docs/motion-variants.md, the toml's comment): a variant belongs to the set
# when, with its constants calibrated on the measured original, it meets
TOL_ORIGINAL_S = 0.03  # the original's power-timed 1.20 s within +-0.03 s (k makes it exact)
TOL_ENERGY = 0.06  # each gear-side energy (2553 / 2254 J, with its friction) within +-6 %
# the via program's extra time (power-timed): measured "about 0.2 s" (read 0.15-0.25 s) with both
# moves' timing uncertain by 0.03 s: 0.09-0.31 s. Every member stays within (0, 0.31] s (none slower
# than the measurement allows) and the SET's range contains +0.2 s; not every member reaches 0.09 s:
# no torque-limited variant does (the README's strict xfail), and the set must span that miss
DT_VIA_MAX_S = 0.31
DT_VIA_SET = (0.09, 0.31)
# Which second constant a variant's calibration fits on the two energies (the first, k, is always
# the root of "original = 1.20 s power-timed"): "friction" = friction_scale at its own timing
# threshold (default 6 %), "threshold" = thesis_timing_power_share at its own friction_scale.
SECOND_CONSTANT = {"torque_directional": "threshold", "friction_plus_25": "threshold",
                   "friction_minus_25": "threshold"}


def _share_of(desc) -> float:
    return float(desc.raw["motion"].get("thesis_timing_power_share", 0.06))


def variant_figures(variant, base_friction, k: float, share: float, scale: float) -> dict:
    """The figures of the membership rule for a variant at (k, timing share, friction scale)."""
    desc = variant.desc
    rigid = build_dynamics(desc, friction=False)
    model = ControllerMotion(dataclasses.replace(motion_parameters(desc), acc_torque_share=k))
    orig_fine = model.run(rigid, START, [PtpSegment(HOME)], step=0.001)
    orig = model.run(rigid, START, [PtpSegment(HOME)])
    via = model.run(rigid, START, [PtpSegment(ADJUSTED, approx=Approximation("cdis", 500.0)),
                                   PtpSegment(HOME)])
    wet = rigid.with_friction(None if base_friction is None else base_friction.scaled(scale, scale))
    energy = np.array([dc_bus(wet.torques(*(np.radians(x) for x in (r.q, r.qd, r.qdd))) * np.radians(r.qd),
                              r.energy_dt_s) for r in (orig, via)])
    t0 = power_timed_duration(rigid, orig_fine, share)
    dt = power_timed_duration(rigid, via, share) - power_timed_duration(rigid, orig, share)
    residual = (energy - MEASURED) / MEASURED
    member = bool(abs(t0 - 1.2) <= TOL_ORIGINAL_S and np.all(np.abs(residual) <= TOL_ENERGY)
                  and 0.0 < dt <= DT_VIA_MAX_S)
    return {"k": k, "share": share, "scale": scale, "t0": t0, "dt": dt, "energy": energy,
            "residual": residual, "saving": 100 * (1 - energy[1] / energy[0]),
            "standstill": (orig.duration_s, via.duration_s), "member": member}


def calibrate_variant(variant, base_friction) -> dict:
    """k (original = 1.20 s power-timed) and the variant's second constant (SECOND_CONSTANT) fitted
    on the two measured energies; rounded as stored (k 4, share 3, scale 3 decimals)."""
    from scipy.optimize import minimize_scalar

    desc = variant.desc
    rigid = build_dynamics(desc, friction=False)
    params = motion_parameters(desc)
    entry = next((e for e in desc_variants_raw(variant) if e.get("name") == variant.name), {})
    scale = float(entry.get("friction_scale", 1.0))
    share = _share_of(desc)

    def k_of(thr: float) -> float:
        def excess(k):
            m = ControllerMotion(dataclasses.replace(params, acc_torque_share=k))
            return power_timed_duration(rigid, m.run(rigid, START, [PtpSegment(HOME)], step=0.001), thr) - 1.2
        return brentq(excess, 0.05, 1.0, xtol=1e-6)

    def cost(k, thr, sc):
        return float(np.sum(variant_figures(variant, base_friction, k, thr, sc)["residual"] ** 2))

    if SECOND_CONSTANT.get(variant.name, "friction") == "threshold":
        best = minimize_scalar(lambda thr: cost(k_of(thr), thr, scale), bounds=(0.01, 0.3),
                               method="bounded", options={"xatol": 2e-4})
        share = round(float(best.x), 3)
        k = round(k_of(share), 4)
    elif variant.name != "default":  # the default's friction is [friction] itself (scale 1)
        k = round(k_of(share), 4)
        best = minimize_scalar(lambda sc: cost(k, share, sc), bounds=(0.0, 3.0), method="bounded",
                               options={"xatol": 1e-4})
        scale = round(float(best.x), 3)
    else:
        k = round(k_of(share), 4)
    return variant_figures(variant, base_friction, k, share, scale)


def desc_variants_raw(variant) -> list[dict]:
    """The [[motion.variant]] tables of the description a variant came from (its own desc has
    none: its [motion] is already applied), read from the file."""
    import tomllib

    return tomllib.loads(Path(variant.desc.path).read_text(encoding="utf-8"))["motion"].get("variant", [])


def print_variants(names=None) -> int:
    from krlopt.robot.description import load_robot

    desc = load_robot()
    base = load_friction(desc)
    print("measured: original 1.20 s power-timed, via program about +0.2 s, 2553 / 2254 J "
          "gear-side with friction")
    print(f"membership: original {1.2:.2f} +- {TOL_ORIGINAL_S} s, energies +-{100 * TOL_ENERGY:.0f} %, "
          f"dt via in (0, {DT_VIA_MAX_S}] s; the set's dt range contains +{MEASURED_DT} s")
    head = (f"{'variant':22s} {'k':>6s} {'thr':>5s} {'fric':>5s} {'t0':>6s} {'dt_via':>6s} {'E0':>7s} "
            f"{'E1':>7s} {'res0%':>6s} {'res1%':>6s} {'sav%':>5s} {'stand0':>6s} {'stand1':>6s} member")
    print(head)
    print("-" * len(head))
    rows = []
    for v in motion_variants(desc, names):
        f = calibrate_variant(v, base)
        rows.append((v, f))
        print(f"{v.name:22s} {f['k']:6.4f} {f['share']:5.3f} {f['scale']:5.3f} {f['t0']:6.3f} "
              f"{f['dt']:+6.3f} {f['energy'][0]:7.1f} {f['energy'][1]:7.1f} {100 * f['residual'][0]:+6.1f} "
              f"{100 * f['residual'][1]:+6.1f} {f['saving']:5.1f} {f['standstill'][0]:6.3f} "
              f"{f['standstill'][1]:6.3f} {'yes' if f['member'] else 'NO'}")
    dts = [f["dt"] for _, f in rows]
    holds = min(dts) <= MEASURED_DT <= max(dts)
    print(f"\nthe set's dt via range: {min(dts):+.3f} ... {max(dts):+.3f} s "
          f"({'contains' if holds else 'does NOT contain'} the measured +{MEASURED_DT} s)")
    print("\ntoml lines (robots/kr210-r2700-2.toml, [[motion.variant]]):")
    for v, f in rows:
        print(f"# {v.name}")
        if v.name == "default":
            print(f"acc_torque_share = {f['k']:.4f}   # in [motion]")
            continue
        print(f"acc_torque_share = {f['k']:.4f}")
        if f["share"] != 0.06:
            print(f"thesis_timing_power_share = {f['share']:.3f}")
        if f["scale"] != 1.0:
            print(f"friction_scale = {f['scale']:.3f}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip the filter-length sweep")
    ap.add_argument("--variants", nargs="*", metavar="NAME",
                    help="re-calibrate the description's controller variants (all, or those named) "
                         "and print their toml lines")
    args = ap.parse_args(argv)
    if args.variants is not None:
        return print_variants(args.variants or None)
    dyn = build_dynamics(friction=False)
    desc = dyn.desc
    print("measured: original 1.20 s, via program about +0.2 s, 2553 / 2254 J gear-side incl. "
          "friction, saving 11.7 %")
    head = (f"{'variant | timing (k calibrated: original = 1.20 s)':72s} {'k':>6s} {'dt_via':>6s} "
            f"{'E0 rig':>7s} {'E1 rig':>7s} {'sav%':>5s} {'c_fric':>7s} {'res0%':>6s} {'res1%':>6s} "
            f"{'sav%':>5s} "
            f"{'A2 v':>5s}")
    print(head)
    print("-" * len(head))
    results = {}
    for label, over in VARIANTS:
        m = calibrated(dyn, variant(desc, over))
        if m is None:
            print(f"{label:72s} the original cannot take 1.20 s (the filter's tail alone is longer)")
            continue
        results[label] = f = figures(dyn, m)
        print(row(label, f))
    poly = PolynomialMotion(1.2).run(dyn, START, [PtpSegment(HOME)])
    fit = cf.calibrate("polynomial")
    print(f"{'thesis polynomial, 1.2 s (both programs)':72s} {'':6s} {'':6s} {fit['rigid_j'][0]:7.1f} "
          f"{fit['rigid_j'][1]:7.1f} {100 * (1 - fit['rigid_j'][1] / fit['rigid_j'][0]):5.1f} "
          f"{fit['c']:7.5f} {fit['residual_pct'][0]:+6.1f} {fit['residual_pct'][1]:+6.1f} "
          f"{fit['saving_pct']:5.1f} {np.abs(poly.qd[:, 1]).max():5.1f}")
    print("\ncolumns: k = acc_torque_share; dt_via [s]; rigid dc-bus energies [J] and saving; c_fric = "
          "Coulomb share of tau_max fitted (tools/calibrate_friction.py, r = 1); residuals of the "
          "friction fit vs 2553 / 2254 J [%]; saving with that friction; A2 v = A2 peak speed [deg/s]")

    print("\npeak accelerations of the original move [deg/s^2], A1..A6:")
    print(f"  {'thesis polynomial 1.2 s':70s}", np.round(np.abs(poly.qdd).max(axis=0), 0))
    for label, f in results.items():
        print(f"  {label:70s}", np.round(f["acc_peak"], 0))

    # An independent check (thesis 3.2, measured vs its 1.2 s polynomial): the real robot's peak
    # accelerations are about 10-20 % lower while it speeds up and, for A1-A3, about the same
    # while it brakes; measured accelerations are the thesis' processing (central second
    # difference of 4 ms samples, 10 Hz Butterworth).
    ref = thesis_phases(poly)
    print("\nspeeding up / braking peaks of the original as the thesis processed its data, "
          "relative to the polynomial's (thesis: about 0.8-0.9 / 1.0):")
    for label, over in VARIANTS:
        if label in results:
            m = calibrated(dyn, variant(desc, over))
            up, brake = thesis_phases(m.run(dyn, START, [PtpSegment(HOME)]))
            up, brake = float(np.median(up / ref[0])), float(np.median(brake / ref[1]))
            print(f"  {label:70s} {up:.2f} / {brake:.2f}")

    if not args.quick:
        print("\nsecond constants (k re-calibrated each time; each is fitted on the energies):")
        for length in (0.0, 0.05, 0.1, 0.15):
            kind = "moving_average" if length else "none"
            over = {**SP, "setpoint_filter": kind, "setpoint_filter_s": length, THRESHOLD: None}
            print(row(f"superpose, MA {1000 * length:.0f} ms | to standstill", figures(dyn, calibrated(
                dyn, variant(desc, over)))))
        for thr in (0.02, 0.04, 0.05, 0.06, 0.07, 0.08, 0.10):
            for name, blend in (("superpose", SP), ("replan", RP)):
                m = calibrated(dyn, variant(desc, {**blend, THRESHOLD: thr}))
                print(row(f"{name}, MA 216 ms | timed at {100 * thr:.0f} % power", figures(dyn, m)))

    # synchronisation: the blend replan from a moving state against a straight line in joint space
    base = variant(desc, RP)
    calib = calibrated(dyn, base)
    via = calib.run(dyn, START, [PtpSegment(ADJUSTED, approx=Approximation("cdis", 500.0)), PtpSegment(HOME)])
    ts = via.info["switch_s"][0]
    after = via.t > ts + calib.params.setpoint_filter_s
    share = (via.q[after] - ADJUSTED) / (HOME - ADJUSTED)
    print(f"\nsynchronisation after the blend (replan): spread of the axes' path shares "
          f"{np.ptp(share, axis=1).max():.2f} (0 = a straight line to HOME)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
