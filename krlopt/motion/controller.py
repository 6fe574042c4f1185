"""The motion the KR C executes for a sequence of PTP motions (domain.md section 8).

Model, per segment (one PTP motion of the program), profiles from the maintained library
`ruckig <https://github.com/pantor/ruckig>`_ (jerk-limited, time-optimal, replans from a
moving state):

* **synchronous PTP** from rest (the first motion, every exact stop): a straight line in joint
  space, q = q0 + s (q1 - q0), with ONE ruckig profile for s in [0, 1] under the tightest of
  the axes' limits divided by their distances; all axes start, change phase and stop together
  and only the leading axis meets a limit. Limits: axis speeds x VEL %, ``$AXIS_JERK``, and
* **accelerations from the dynamics** (the "higher motion profile"): per axis
  ``a_max_i = ACC/100 * (k * tau_max_i - |tau_hold_i(q)|) / M_ii(q)``, the smaller of its
  values at the segment's programmed start and end point, for speeding up and braking alike
  (floored at 10 % of k tau_max / M_ii), with the static torque from the RNEA (weight
  compensation and payload included) and the joint-space inertia M from Pinocchio's CRBA on
  the same model; ``k`` (``acc_torque_share``) is calibrated. ``acceleration =
  "torque_directional"`` (a study variant) gives each phase its own: speeding up along the
  axis' motion ``(k tau_max_i - d_i tau_hold_i(q0)) / M_ii(q0)`` at the start point, braking
  ``(k tau_max_i + d_i tau_hold_i(q1)) / M_ii(q1)`` at the end point (d_i the sign of the
  axis' motion: the holding torque eats the headroom of a motion against gravity and adds to
  its braking). Rotor inertias are not in M (not published); ``k`` absorbs them
  (``acceleration = "torque_rotor"`` adds the ``[drives]`` estimates to ``"torque"``,
  ``"planning"`` uses the constant planning table, ``acceleration_cap_deg_s2`` caps them:
  sensitivity studies). Without a Pinocchio model, the description's planning accelerations x
  ACC % are used;
* **approximate positioning**: ``C_DIS`` starts the blend when the TCP (of the move's tool)
  comes closer than ``$APO.CDIS`` mm to the via target, ``C_PTP`` when the leading axis comes
  closer than ``$APO.CPTP`` % of ``$APO_DIS_PTP``, ``C_VEL`` when the leading axis' speed falls
  below CVEL % of its programmed speed; never before ``blend_not_before`` (half) of the
  segment's planned time; an exact stop otherwise. The controller's own blend contour is not
  published; ``[motion] blend`` chooses the model's:

  - ``"superpose"`` (default): every PTP is its own synchronous rest-to-rest profile, the next
    one starting at the switch time; the setpoint is the sum of their displacements (both
    motions stay the synchronous PTPs KUKA documents; "not before the middle" keeps the summed
    speeds within the limits, as the first motion brakes from there);
  - ``"replan"``: ruckig replans all six axes from the moving state, each axis limited by the
    larger of its limits in the two synchronous PTPs it blends (``blend_limits``);

  with ``blend_within_speed_limits = true`` (default false) a superposed blend never commands an
  axis faster than its speed limit (x the larger VEL % of the two motions): where the summed
  speeds would exceed it, the next motion starts later, at the first time (on a 1 ms grid) from
  which the sum stays within the limits (a replan keeps them by construction);
* **setpoint filter** ``$DEF_FLT_PTP`` (its type is not published): ``setpoint_filter``
  ``"moving_average"`` (default: over the last ``setpoint_filter_s`` of the planned setpoints,
  evaluated exactly, q_f = (P(t) - P(t - T)) / T with P the integral of the piecewise-cubic
  setpoint; adds T to a stop-to-stop move), ``"first_order"`` / ``"second_order"`` (the same
  mean delay T / 2, discretised on the grid, standstill within ``standstill_tolerance_deg``),
  ``"moving_average_lag"`` (the moving average over T followed by a first-order lag of time
  constant ``setpoint_filter_lag_s``: both pure forms are its limits) or ``"none"``.

Structural choices and their study: ``tools/study_controller_model.py`` and the README ("The
motion the controller runs"). The calibration's timing (the thesis timed its measurements at a
summed-power threshold) is :func:`power_timed_duration`.

The blend decision is taken on the planned (unfiltered) setpoints. ``duration_s`` runs from the
start of the motion to standstill at the last target (planned end + T). Energy convention:
``energy_dt_s = step``, i.e. E = sum_k P(t_k) * step over the grid 0, step, ..., duration; the
power vanishes at both ends (rest), so this is the trapezoid rule (the thesis' polynomial uses
t_e / N instead, :mod:`krlopt.motion.trajectory`).

Parameters are data (``[motion]`` of the robot description, read only by
:func:`motion_parameters`). Speed: ruckig's per-axis profiles (a brake pre-profile and seven
constant-jerk phases) are evaluated, and filtered, by compiled kernels over the whole grid
(:mod:`.setpoint_kernels`); a superposed run (every variant but the replan blend) is ruckig plus
two compiled passes, its blend starts, accelerations and path limits too, bit for bit the numpy
path kept for the other structures (``_COMPILED = False`` runs everything through it;
``benchmarks/bench_motion.py``: about 0.2 ms per two-segment run, 0.6 ms before).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from itertools import accumulate

import numpy as np
import pinocchio as pin
import ruckig
from numba import njit
from scipy.signal import lfilter

from ..errors import RobotError
from .base import PlanningError, PtpSegment, SampledMotion
from .setpoint_kernels import (
    CDIS,
    CPTP,
    CVEL,
    _dh_positions_kernel,
    _filtered_kernel,
    _integrals_kernel,
    _raw_kernel,
    _switch,
    segments_at,
    superposed_samples,
    superposed_sources,
)
from .setpoint_kernels import PIECES as _PIECES
from .setpoint_kernels import SWITCH_POINTS as _SWITCH_POINTS
from .trajectory import sample_times

_MODES = {"cdis": CDIS, "cptp": CPTP, "cvel": CVEL}
_FLOOR = 0.02  # least share of an axis' own limits in a replan (a short axis must still stop)


@dataclass(frozen=True)
class MotionParameters:
    """The executed-motion model's numbers for one robot (units: deg, s)."""

    speed_deg_s: np.ndarray  # (6,) axis speeds at VEL 100 % ([limits] speed_deg_s)
    jerk_deg_s3: np.ndarray  # (6,) $AXIS_JERK
    setpoint_filter_s: float  # $DEF_FLT_PTP
    apo_dis_ptp_deg: np.ndarray  # (6,) $APO_DIS_PTP
    blend_not_before: float  # share of a segment's planned time before which no blend starts
    acc_torque_share: float  # k: share of [limits] torque_nm available at ACC 100 % (calibrated)
    torque_nm: np.ndarray  # (6,) [limits] torque_nm
    fallback_acc_deg_s2: np.ndarray  # (6,) [planning] acceleration_deg_s2 (no dynamics model)
    setpoint_filter: str = "moving_average"  # the filter's form: FILTERS
    standstill_tolerance_deg: float = 0.01  # an IIR filter's standstill: every axis this close
    blend: str = "superpose"  # BLENDS: how a blend joins two PTP motions
    acceleration: str = "torque"  # ACCELERATIONS: where the allowed accelerations come from
    rotor_inertia_kgm2: np.ndarray | None = None  # (6,) [drives], with "torque_rotor"
    gear_ratio: np.ndarray | None = None  # (6,) |motor -> output| of [gears], with "torque_rotor"
    acceleration_cap_deg_s2: np.ndarray | None = None  # (6,) at ACC 100 % (the motors' limit); inf: none
    acc_percent_exponent: np.ndarray | None = None  # (6,) p: a x (ACC / 100)^p; None: linear (p = 1)
    vel_knee_percent: np.ndarray | None = None  # (6,) VEL % from which the full acceleration applies
    vel_exponent: np.ndarray | None = None  # (6,) e: below the knee a x (VEL / knee)^e (2: constant distance)
    blend_within_speed_limits: bool = False  # a superposed blend delays the next motion to keep the speeds
    setpoint_filter_lag_s: float = 0.0  # "moving_average_lag": the lag's time constant after the average


FILTERS = ("moving_average", "first_order", "second_order", "moving_average_lag", "none")
BLENDS = ("replan", "superpose", "quintic")
# "torque": (k tau_max - |tau_hold|) / M_ii for both phases; "torque_directional": (k tau_max -/+
# d tau_hold) / M_ii for speeding up at the start / braking at the end point; "torque_rotor": "torque"
# with the rotors' reflected inertia J_rotor / i^2 ([drives], [gears]) added to M_ii;
# "planning": k x [planning] acceleration_deg_s2 / 0.5 (constant per axis, the fallback; k = 0.5
# is the table itself)
ACCELERATIONS = ("torque_directional", "torque", "torque_rotor", "planning")


# every key [motion] may hold ("variant": the [[motion.variant]] list, krlopt.motion.variants)
MOTION_KEYS = ("jerk_deg_s3", "setpoint_filter", "setpoint_filter_s", "standstill_tolerance_deg",
               "apo_dis_ptp_deg", "blend_not_before", "blend", "acceleration", "acceleration_cap_deg_s2",
               "acc_torque_share", "thesis_timing_power_share", "acc_percent_exponent",
               "vel_acceleration_knee_percent", "vel_acceleration_exponent", "blend_within_speed_limits",
               "setpoint_filter_lag_s")


class MotionDataError(RobotError, ValueError):
    """A robot description's [motion] data is missing or invalid (names the file and the key)."""


def _vec6(table: dict, key: str, desc, positive: bool = True) -> np.ndarray:
    if key not in table:
        raise MotionDataError(f"{desc.path}: [motion] {key} is missing (the controller motion needs it)")
    try:
        v = np.asarray(table[key], dtype=float)
    except (TypeError, ValueError):
        v = np.full(0, np.nan)  # not numbers: the message below
    v = np.broadcast_to(v, (6,)).copy() if v.ndim == 0 else v
    if v.shape != (6,) or not np.all(np.isfinite(v)) or np.any(v <= 0 if positive else v < 0):
        what = "positive" if positive else "non-negative"
        raise MotionDataError(f"{desc.path}: [motion] {key} must be 6 {what} numbers, got {table[key]!r}")
    return v


def _number(table: dict, key: str, default, desc) -> float:
    value = table.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise MotionDataError(f"{desc.path}: [motion] {key} must be a number, got {value!r}")
    return float(value)


def _word(table: dict, key: str, default: str, allowed: tuple, desc) -> str:
    value = table.get(key, default)
    if value not in allowed:
        raise MotionDataError(f"{desc.path}: [motion] {key} must be one of {allowed}, got {value!r}")
    return str(value)


def motion_parameters(desc) -> MotionParameters:
    """The model's parameters from ``desc.raw["motion"]`` and the description's limits.

    The one place they are read (never cached by robot name: a machine-data overlay may change
    them on a description). Missing or invalid data: :class:`MotionDataError` naming the file
    and the key.
    """
    table = desc.raw.get("motion")
    if table is None:
        raise MotionDataError(f"{desc.path}: no [motion] section: the controller motion model needs "
                              "jerk_deg_s3, setpoint_filter_s, apo_dis_ptp_deg and acc_torque_share")
    if not isinstance(table, dict):
        raise MotionDataError(f"{desc.path}: [motion] must be a table")
    unknown = sorted(set(table) - set(MOTION_KEYS) - {"variant"})
    if unknown:
        raise MotionDataError(f"{desc.path}: [motion] unknown key(s) {', '.join(unknown)} "
                              f"(known: {', '.join(MOTION_KEYS)}, variant)")
    if "acc_torque_share" not in table:
        raise MotionDataError(f"{desc.path}: [motion] acc_torque_share is missing (the calibrated share "
                              "of torque_nm the accelerations may use)")
    share = _number(table, "acc_torque_share", None, desc)
    filt = _number(table, "setpoint_filter_s", 0.0, desc)
    half = _number(table, "blend_not_before", 0.5, desc)
    lag = _number(table, "setpoint_filter_lag_s", 0.0, desc)
    if not (0 <= lag < 5.0):
        raise MotionDataError(f"{desc.path}: [motion] setpoint_filter_lag_s must be in [0, 5) s, got {lag!r}")
    tol = _number(table, "standstill_tolerance_deg", 0.01, desc)
    if not (0 < share <= 1.0):
        raise MotionDataError(f"{desc.path}: [motion] acc_torque_share must be in (0, 1], got {share!r}")
    if not (0 <= filt < 5.0):
        raise MotionDataError(f"{desc.path}: [motion] setpoint_filter_s must be in [0, 5) s, got {filt!r}")
    if not (0 <= half < 1.0):
        raise MotionDataError(f"{desc.path}: [motion] blend_not_before must be in [0, 1), got {half!r}")
    if not (tol > 0):
        raise MotionDataError(f"{desc.path}: [motion] standstill_tolerance_deg must be positive, got {tol!r}")
    if "thesis_timing_power_share" in table:
        timing = _number(table, "thesis_timing_power_share", None, desc)
        if not (0 < timing < 1):
            raise MotionDataError(f"{desc.path}: [motion] thesis_timing_power_share must be in (0, 1), "
                                  f"got {timing!r}")
    kind = _word(table, "setpoint_filter", "moving_average", FILTERS, desc)
    within = table.get("blend_within_speed_limits", False)
    if not isinstance(within, bool):
        raise MotionDataError(f"{desc.path}: [motion] blend_within_speed_limits must be true or false, "
                              f"got {within!r}")
    blend = _word(table, "blend", "superpose", BLENDS, desc)
    accel = _word(table, "acceleration", "torque", ACCELERATIONS, desc)
    rotor = ratio = None
    if accel == "torque_rotor":
        drives = desc.raw.get("drives", {})
        if "rotor_inertia_kgm2" not in drives or desc.gear_ratio is None:
            raise MotionDataError(f"{desc.path}: [motion] acceleration = \"torque_rotor\" needs [drives] "
                                  "rotor_inertia_kgm2 and [gears] ratio")
        rotor = np.asarray(drives["rotor_inertia_kgm2"], dtype=float)
        ratio = np.abs(np.asarray(desc.gear_ratio, dtype=float))
    cap = table.get("acceleration_cap_deg_s2")
    if cap is not None:
        try:
            cap = np.broadcast_to(np.asarray(cap, dtype=float), (6,)).copy()
        except (TypeError, ValueError):
            cap = np.full(6, np.nan)  # the message below
        if np.any(np.isnan(cap)) or np.any(cap <= 0):
            raise MotionDataError(f"{desc.path}: [motion] acceleration_cap_deg_s2 must be 6 positive numbers "
                                  f"(inf: no cap), got {table['acceleration_cap_deg_s2']!r}")
    acc_exp = _vec6(table, "acc_percent_exponent", desc) if "acc_percent_exponent" in table else None
    knee = vel_exp = None
    if "vel_acceleration_knee_percent" in table:
        knee = _vec6(table, "vel_acceleration_knee_percent", desc, positive=False)
        if np.any(knee > 100):
            got = table["vel_acceleration_knee_percent"]
            raise MotionDataError(f"{desc.path}: [motion] vel_acceleration_knee_percent must be 6 values in "
                                  f"[0, 100] (0: no VEL dependence), got {got!r}")
        vel_exp = _vec6(table, "vel_acceleration_exponent", desc)
    elif "vel_acceleration_exponent" in table:
        raise MotionDataError(f"{desc.path}: [motion] vel_acceleration_exponent needs "
                              "vel_acceleration_knee_percent (the VEL % from which it no longer applies)")
    return MotionParameters(
        speed_deg_s=np.asarray(desc.speed_deg_s, dtype=float),
        jerk_deg_s3=_vec6(table, "jerk_deg_s3", desc),
        setpoint_filter_s=filt,
        apo_dis_ptp_deg=_vec6(table, "apo_dis_ptp_deg", desc),
        blend_not_before=half,
        acc_torque_share=share,
        torque_nm=np.asarray(desc.torque_nm, dtype=float),
        fallback_acc_deg_s2=np.asarray(desc.planning_acceleration_deg_s2, dtype=float),
        setpoint_filter=kind, standstill_tolerance_deg=tol, blend=blend,
        acceleration=accel, rotor_inertia_kgm2=rotor, gear_ratio=ratio, acceleration_cap_deg_s2=cap,
        acc_percent_exponent=acc_exp, vel_knee_percent=knee, vel_exponent=vel_exp,
        blend_within_speed_limits=within, setpoint_filter_lag_s=lag,
    )


def percent_factors(par: MotionParameters, acc_percent, vel_percent=None) -> np.ndarray:
    """Per segment and axis (S, 6), the share of the ACC-100 %, VEL-100 % acceleration that a
    motion at ACC and VEL % (each (S,)) may use (domain.md section 10, real KUKA recordings):

    * ACC % is a share of the acceleration TORQUE and not linear in acceleration: (ACC/100)^p
      per axis (``acc_percent_exponent``; none: p = 1, linear);
    * the acceleration grows with VEL % until a torque limit caps it: min(1, (VEL/knee)^e) per
      axis (``vel_acceleration_knee_percent``, ``vel_acceleration_exponent``; e = 2 keeps the
      acceleration distance constant; a knee of 0, or none: no VEL dependence).
    """
    if all(a == 100.0 for a in acc_percent) and (vel_percent is None or par.vel_knee_percent is None
                                                 or all(v == 100.0 for v in vel_percent)):
        return np.ones((len(acc_percent), 6))  # 1 ** p and min(1, 100 / knee) ** e: exactly 1
    acc = np.asarray(acc_percent, dtype=float)[:, None] / 100.0
    out = acc if par.acc_percent_exponent is None else acc ** par.acc_percent_exponent[None, :]
    out = np.broadcast_to(out, (len(acc), 6))
    if par.vel_knee_percent is not None and vel_percent is not None:
        vel = np.asarray(vel_percent, dtype=float)[:, None]
        knee = par.vel_knee_percent[None, :]
        ratio = np.divide(vel, knee, out=np.ones((len(vel), 6)), where=knee > 0)
        out = out * np.minimum(1.0, ratio) ** par.vel_exponent[None, :]
    return out


# ---------------------------------------------------------------- piecewise constant-jerk setpoints

def _plan_arrays(traj: ruckig.Trajectory):
    """A ruckig plan as pieces (6, 9): local start time, jerk and the state at each start.

    Pieces 0-1 are the brake pre-profile (empty when there is none), 2-8 the seven phases.
    """
    profs = traj.profiles[0]
    if len(profs) == 1:
        return tuple(x[None, :] for x in _path_pieces(profs[0]))
    brakes = [pr.brake for pr in profs]
    bdur = np.array([b.duration for b in brakes])
    bt = np.array([b.t for b in brakes])
    t = np.array([pr.t for pr in profs])
    s = np.empty((len(profs), _PIECES))
    s[:, 0] = 0.0
    s[:, 1] = bt[:, 0]
    s[:, 2] = bdur
    s[:, 3:] = bdur[:, None] + np.cumsum(t[:, :-1], axis=1)
    j = np.concatenate((np.array([b.j for b in brakes]), np.array([pr.j for pr in profs])), axis=1)
    p = np.concatenate((np.array([b.p for b in brakes]), np.array([pr.p for pr in profs])[:, :7]), axis=1)
    v = np.concatenate((np.array([b.v for b in brakes]), np.array([pr.v for pr in profs])[:, :7]), axis=1)
    a = np.concatenate((np.array([b.a for b in brakes]), np.array([pr.a for pr in profs])[:, :7]), axis=1)
    none = bdur == 0.0  # no brake: the two brake pieces are empty at 0 and hold the first state
    if none.any():
        for arr in (p, v, a):
            arr[none, :2] = arr[none, 2:3]
        j[none, :2] = 0.0
    return s, j, p, v, a


def _path_pieces(pr) -> np.ndarray:
    """:func:`_plan_arrays` of a one-axis plan (the synchronous PTP's path) as one (5, 9) array:
    start times, jerk, position, speed, acceleration (the same values, fewer temporaries)."""
    b = pr.brake
    bdur = b.duration
    # the phases' starts: bdur + np.cumsum(t[:-1]), the cumulative sum in plain floats (the same
    # sequential additions, without numpy's calls on six numbers)
    out = np.array([[0.0, b.t[0], bdur, *(bdur + c for c in accumulate(pr.t[:-1]))], [*b.j, *pr.j],
                    [*b.p, *pr.p[:7]], [*b.v, *pr.v[:7]], [*b.a, *pr.a[:7]]])
    if bdur == 0.0:  # no brake: the two brake pieces are empty at 0 and hold the first state
        out[2:, :2] = out[2:, 2:3]
        out[1, :2] = 0.0
    return out


def _with_rest(pieces, t_end: float, q_end):
    """Append a rest piece at ``q_end`` from ``t_end`` on."""
    out = tuple(np.empty((6, x.shape[1] + 1)) for x in pieces)
    for x, o, last in zip(pieces, out, (t_end, 0.0, np.asarray(q_end, float), 0.0, 0.0), strict=True):
        o[:, :-1] = x
        o[:, -1] = last
    return out


class _Setpoint:
    """Piecewise constant-jerk setpoints of six axes; the last piece (rest) runs forever.

    Pieces (6, P): start times (non-decreasing per axis), jerk, position, speed and
    acceleration at each start, and the integral of the position from 0 to each start.
    Evaluated by compiled kernels (one pass per axis over sorted times).
    """

    def __init__(self, pieces):
        s, j, p, v, a = (np.ascontiguousarray(x, dtype=float) for x in pieces)
        cum = np.empty_like(s)
        _integrals_kernel(s, j, p, v, a, cum)
        self.arrays = (s, j, p, v, a, cum)

    def at(self, t, integral: bool = False):
        """Position, speed, acceleration (M, 6) at sorted times t (M,) (and the integral of q)."""
        t = np.ascontiguousarray(t, dtype=float)
        out = np.empty((4, len(t), 6))
        _raw_kernel(*self.arrays, t, out)
        return (out[0], out[1], out[2], out[3]) if integral else (out[0], out[1], out[2])

    def filtered(self, t, filt: float, start):
        """The moving average over ``filt`` [s] > 0: position, speed, acceleration (M, 6)."""
        out = np.empty((3, len(t), 6))
        _filtered_kernel(*self.arrays, np.ascontiguousarray(t, dtype=float), float(filt),
                         np.ascontiguousarray(start, dtype=float), out)
        return out[0], out[1], out[2]


def _with_lead(pieces, t0: float, q_start):
    """Shift pieces by ``t0`` and rest at ``q_start`` from 0 to ``t0`` (integral from 0)."""
    out = tuple(np.empty((6, x.shape[1] + 1)) for x in pieces)
    for x, o, first in zip(pieces, out, (0.0, 0.0, np.asarray(q_start, float), 0.0, 0.0), strict=True):
        o[:, 1:] = x
        o[:, 0] = first
    out[0][:, 1:] += t0
    return out


def _sum(sources, start, evaluate):
    """Position, speed, acceleration of the sum of the sources' displacements from ``start``."""
    if len(sources) == 1:
        sp, q0 = sources[0]
        q, qd, qdd = evaluate(sp, q0)
        return q + (start - q0), qd, qdd
    q, qd, qdd = start.copy(), 0.0, 0.0
    for sp, q0 in sources:
        a, b, c = evaluate(sp, q0)
        q, qd, qdd = q + (a - q0), qd + b, qdd + c
    return q, qd, qdd


def _iir(setpoints, start, target, t_end: float, kind: str, length: float, tol: float, step: float,
         lag_s: float = 0.0):
    """A first- or second-order (two equal first-order stages) low-pass of the setpoints.

    Its time constants give the moving average's mean delay ``length`` / 2 (first order:
    tau = length / 2; second: tau = length / 4 per stage). Discretised on the sample grid
    (first-order hold of the input); standstill is where every axis stays within ``tol`` deg of
    the last target (the crossing interpolated), the duration's end. ``"moving_average_lag"``: the
    exact moving average over ``length``, then one first-order stage of time constant ``lag_s``.
    ``setpoints(t, T)``: the summed setpoints at times t, moving-averaged over T > 0 (0: raw).
    """
    stages = 2 if kind == "second_order" else 1
    ma = length if kind == "moving_average_lag" else 0.0
    tau = lag_s if kind == "moving_average_lag" else length / (2.0 * stages)
    tail = ma + tau * (np.log(max(float(np.abs(target - start).max()), tol) / tol) + 4.0 * stages)
    n = int(np.ceil((t_end + tail) / step)) + 1
    tf = step * np.arange(n)
    q, qd, qdd = setpoints(tf, ma)
    alpha = np.exp(-step / tau)
    b, a = np.array([(1 - alpha) / 2, (1 - alpha) / 2]), np.array([1.0, -alpha])
    x = np.stack((q - start, qd, qdd))  # (3, n, 6), rest (0) before the start
    for _ in range(stages):
        x = lfilter(b, a, x, axis=1)
    dev = np.abs(x[0] - (target - start)).max(axis=1)
    out = np.flatnonzero(dev > tol)
    k = int(out[-1]) if out.size else 0
    if k + 1 >= n:
        raise PlanningError("the setpoint filter does not settle within its tail")
    frac = (dev[k] - tol) / (dev[k] - dev[k + 1])
    duration = float(tf[k] + frac * step)
    m = int(np.floor(duration / step + 1e-9))
    t = np.append(tf[:m + 1], duration) if duration - tf[m] > 1e-9 * step else tf[:m + 1]
    last = x[:, m] + (x[:, m + 1] - x[:, m]) * (duration - tf[m]) / step
    x = np.concatenate((x[:, :m + 1], last[:, None]), axis=1)[:, :len(t)]
    return t, x[0] + start, x[1], x[2]


_PARAMS: dict[int, tuple] = {}  # id(desc) -> (desc, its MotionParameters); see _parameters_of
_PARAMS_KEPT = 64
_PAR_KEYS: dict[int, tuple] = {}  # id(parameters) -> (parameters, _parameters_key)
_KINEMATICS: dict[int, tuple] = {}  # id(desc) -> (desc, what its forward kinematics depend on)
_MEMO_KEPT = 32  # runs a run_shared memo keeps (the variants of one candidate run one after another)
# the description's fields its forward kinematics read (the C_DIS blend start's TCP distance)
_KINEMATIC_FIELDS = ("theta_offset_deg", "d_m", "a_m", "alpha_deg", "flange_abc_deg", "sign", "offset_deg",
                     "urdf_path", "urdf_joints", "urdf_flange", "dh_sign", "dh_offset_deg")


def _remembered(store: dict, desc, make):
    """``make(desc)`` once per description (or parameters) object, kept alive by the entry so
    that its id stays unique (a machine-data overlay is a new object)."""
    entry = store.get(id(desc))
    if entry is None or entry[0] is not desc:
        if len(store) >= _PARAMS_KEPT:
            store.pop(next(iter(store)))
        entry = store[id(desc)] = (desc, make(desc))
    return entry[1]


def _parameters_of(desc) -> MotionParameters:
    """:func:`motion_parameters` of ``desc``, read once per description object."""
    return _remembered(_PARAMS, desc, motion_parameters)


def _bytes(x):
    return None if x is None else (np.asarray(x).dtype.str, np.asarray(x).tobytes()) \
        if isinstance(x, np.ndarray) else repr(x)


def _kinematics_key(desc) -> tuple:
    return _remembered(_KINEMATICS, desc,
                       lambda d: tuple(_bytes(getattr(d, f, None)) for f in _KINEMATIC_FIELDS))


def _path_limits(dist, moving, amax, vmax=None, jerk=None) -> list[float]:
    """The synchronous PTP's path limits: each axis' limit over its distance, the least over the
    moving axes, for speeding up, braking (``amax`` (6, 2)), and the speed and jerk when given
    (a compiled loop: the same quotients and minima as numpy's, a few calls per run)."""
    if vmax is None:
        return _path_limits_kernel(dist, moving, amax, amax[:, 0], amax[:, 0], 2).tolist()
    vmax, jerk = np.asarray(vmax, dtype=float), np.asarray(jerk, dtype=float)
    return _path_limits_kernel(dist, moving, amax, vmax, jerk, 4).tolist()


@njit(cache=True)
def _path_limits_kernel(dist, moving, amax, vmax, jerk, rows):
    out = np.full(rows, np.inf)
    for i in range(dist.shape[0]):
        if moving[i]:
            d = dist[i]
            out[0] = min(out[0], amax[i, 0] / d)
            out[1] = min(out[1], amax[i, 1] / d)
            if rows == 4:
                out[2] = min(out[2], vmax[i] / d)
                out[3] = min(out[3], jerk[i] / d)
    return out


def _path_accelerations(points, acc) -> tuple:
    """Per segment from rest, the path accelerations (speeding up, braking) of its synchronous
    PTP as :meth:`_Planner.plan` computes them: all a superposed run reads of ``acc``."""
    out = np.empty((len(points) - 1, 5))
    _ptp_limits_kernel(np.ascontiguousarray(points, dtype=float), np.ascontiguousarray(acc, dtype=float),
                       _NO_CAP, np.full(len(out), 100.0), _NO_CAP, out)
    return tuple((a, b) if moving else (0.0, 0.0) for moving, a, b, _, _ in out.tolist())


@njit(cache=True)
def _ptp_limits_kernel(points, amax, speed, vel_percent, jerk, out):
    """:func:`_path_limits` of every segment between points (S + 1, 6) from rest, with
    ``amax`` (S, 6, 2) and the axes' speeds ``speed`` (6,) x VEL % (S,) / 100: out (S, 5) =
    whether an axis moves, then the path's speeding up, braking, speed and jerk limits (the same
    quotients and minima)."""
    for n in range(out.shape[0]):
        out[n, 0] = 0.0
        out[n, 1:] = np.inf
        share = vel_percent[n] / 100.0
        for i in range(6):
            d = np.abs(points[n + 1, i] - points[n, i])
            if d > 1e-12:
                out[n, 0] = 1.0
                out[n, 1] = min(out[n, 1], amax[n, i, 0] / d)
                out[n, 2] = min(out[n, 2], amax[n, i, 1] / d)
                out[n, 3] = min(out[n, 3], speed[i] * share / d)
                out[n, 4] = min(out[n, 4], jerk[i] / d)


def _run_key(model, desc, par, points, segments, acc, tool, step, next_motion) -> tuple:
    """Everything :meth:`ControllerMotion._sampled` reads, the accelerations known: the model's
    own settings, the kinematics (the blend start), the [motion] constants other than the ones
    :meth:`ControllerMotion.accelerations` has consumed, the points and segments, ``acc`` (for a
    superposed blend only the path accelerations it plans with), and ``next_motion``, what the
    next motion's start reads (:meth:`ControllerMotion._next_key`)."""
    segs = tuple((s.vel_percent, s.acc_percent, s.approx.mode, float(s.approx.value), s.approx.blends)
                 for s in segments)
    used = _path_accelerations(points, acc) if par.blend == "superpose" else _bytes(acc)
    constants = _remembered(_PAR_KEYS, par, _parameters_key)
    return (model.name, model.blend_limits, _kinematics_key(desc), constants, _bytes(points), segs, used,
            id(tool), float(step), next_motion)


# MotionParameters fields that only ControllerMotion.accelerations reads: a run whose
# accelerations are known does not depend on them, so variants differing only here share it.
_ACCELERATION_FIELDS = frozenset({
    "acc_torque_share", "torque_nm", "fallback_acc_deg_s2", "acceleration", "rotor_inertia_kgm2",
    "gear_ratio", "acceleration_cap_deg_s2", "acc_percent_exponent", "vel_knee_percent", "vel_exponent"})


def _parameters_key(par) -> tuple:
    """The [motion] constants a run reads besides the accelerations (:func:`_run_key`): every
    field of ``par`` but :data:`_ACCELERATION_FIELDS`, so that a field added later keys the run
    (over-keying only loses sharing; under-keying would share a run wrongly)."""
    return tuple((f.name, _bytes(getattr(par, f.name))) for f in dataclasses.fields(par)
                 if f.name not in _ACCELERATION_FIELDS)


_DATA: dict = {}  # Pinocchio work data per model (models live in build_dynamics' cache)


def _pin_data(model):
    entry = _DATA.get(id(model))
    if entry is None or entry[0] is not model:
        entry = _DATA[id(model)] = (model, model.createData())
    return entry[1]


_POINTS: dict[tuple, tuple] = {}  # (model, kernel, points) -> (hold, diag); see _point_dynamics
_POINTS_KEPT = 256


def _point_dynamics(dyn, points_deg: np.ndarray):
    """Holding torques (P, 6) [Nm] (RNEA at rest, compensation and payload included) and the
    joint-space inertia's diagonal (P, 6) (CRBA) at P points [deg], remembered for the last few
    point sets: the controller variants of one description share the arm's models
    (build_dynamics), so every variant run on the same segments reuses the first one's."""
    kernel = getattr(dyn, "kernel", None)
    key = (id(dyn.model), id(kernel), points_deg.shape, points_deg.tobytes())
    hit = _POINTS.get(key)
    if hit is not None and hit[0] is dyn.model and hit[1] is kernel:
        return hit[2], hit[3]
    q = np.radians(points_deg)
    hold = np.asarray(dyn.gravity(q), dtype=float)  # (P, 6) controller axes' signs (friction 0 at rest)
    data = _pin_data(dyn.model)
    theta = np.radians(dyn.desc.offset_deg) + dyn.desc.sign * q  # the model's joint values
    diag = np.array([np.diag(pin.crba(dyn.model, data, th)) for th in theta])  # sign^2 = 1
    hold.flags.writeable = diag.flags.writeable = False  # shared between runs
    if len(_POINTS) >= _POINTS_KEPT:
        _POINTS.pop(next(iter(_POINTS)))
    _POINTS[key] = (dyn.model, kernel, hold, diag)
    return hold, diag


class _Planner:
    """ruckig for one PTP segment: from rest a straight line in joint space, else a replan.

    From rest (every exact stop, the first segment) the synchronous PTP is planned as ONE
    path parameter s in [0, 1] (q = q0 + s (q1 - q0)) with the tightest of the axes' limits
    divided by their distances: all axes start, change phase and stop together and only the
    leading axis meets its limit (ruckig's own phase synchronisation falls back to time
    synchronisation whenever a scaled profile would break another axis' jerk limit). From a
    moving state (a blend) ruckig plans all six axes from position, speed and acceleration,
    phase-synchronised where possible, else time-synchronised.
    """

    def __init__(self, jerk):
        self.jerk = np.asarray(jerk, dtype=float)
        self.gen1, self.inp1, self.traj1 = ruckig.Ruckig(1), ruckig.InputParameter(1), ruckig.Trajectory(1)
        self.gen6, self.inp6, self.traj6 = ruckig.Ruckig(6), ruckig.InputParameter(6), ruckig.Trajectory(6)
        self.inp6.synchronization = ruckig.Synchronization.Phase
        self.inp6.max_jerk = self.jerk
        self.inp1.current_position, self.inp1.target_position = [0.0], [1.0]

    def plan(self, state, target, vmax, amax, n: int, replan=None):
        """Pieces (6, 9) in local time and the duration [s] of the segment to ``target``.

        ``replan``: (speed, acceleration, jerk) per axis for a plan from a moving state
        (default: the axes' own limits).
        """
        q0, v0, a0 = state
        if not (np.any(v0) or np.any(a0)):
            path, dur = self.path(q0, target, vmax, amax, n)
            if path is None:
                z = np.zeros((6, _PIECES))
                return (z, z.copy(), np.repeat(q0[:, None], _PIECES, 1), z.copy(), z.copy()), 0.0
            d = (target - q0)[:, None]
            pieces = (np.repeat(path[:1], 6, 0), d * path[1:2], q0[:, None] + d * path[2:3],
                      d * path[3:4], d * path[4:5])
            return pieces, dur
        inp = self.inp6
        inp.current_position, inp.current_velocity, inp.current_acceleration = q0, v0, a0
        inp.target_position = target
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = replan if replan is not None \
            else (vmax, amax.min(axis=-1), self.jerk)
        self._check(self.gen6, inp, self.traj6, n)
        return _plan_arrays(self.traj6), float(self.traj6.duration)

    def path(self, q0, target, vmax, amax, n: int):
        """The synchronous PTP from rest at ``q0`` to ``target``: its path parameter's pieces
        (5, 9) (:func:`_path_pieces`) and duration [s]; (None, 0.0) when no axis moves."""
        dist = np.abs(target - q0)
        moving = dist > 1e-12
        if not moving.any():
            return None, 0.0
        return self.path_of(*_path_limits(dist, moving, amax, vmax, self.jerk), n)

    def path_of(self, speed_up: float, brake: float, speed: float, jerk: float, n: int):
        """:meth:`path` from the path's limits."""
        inp = self.inp1
        inp.max_velocity = [speed]
        inp.max_jerk = [jerk]
        inp.max_acceleration, inp.min_acceleration = [speed_up], [-brake]  # s runs 0 -> 1
        self._check(self.gen1, self.inp1, self.traj1, n)
        return _path_pieces(self.traj1.profiles[0][0]), float(self.traj1.duration)

    def synchronous_limits(self, q0, target, vmax, amax):
        """Per-axis limits of the synchronous PTP q0 -> target: the path limits x distance.

        Each axis gets the speed, acceleration and jerk it has in that PTP (only the leading
        axis its own), floored at ``_FLOOR`` of its own so that a short axis can still stop.
        """
        dist = np.abs(target - q0)
        moving = dist > 1e-12
        if not moving.any():
            return vmax, amax, self.jerk
        out = []
        for x in (vmax, amax, self.jerk):
            path = np.min(x[moving] / dist[moving])
            out.append(np.maximum(path * dist, _FLOOR * x))
        return out

    @staticmethod
    def _check(gen, inp, traj, n: int) -> None:
        """Plan ``inp`` into ``traj``; no profile is a :class:`PlanningError`, whether ruckig
        says so by its result or by raising (its binding raises RuckigError for a failed
        synchronisation, e.g. a blend whose state sits at a speed limit)."""
        try:
            result = gen.calculate(inp, traj)
        except ruckig.RuckigError as exc:
            why = str(exc).strip().splitlines()[0]
            raise PlanningError(f"ruckig cannot plan PTP segment {n + 1}: {why}") from exc
        if result not in (ruckig.Result.Working, ruckig.Result.Finished):
            raise PlanningError(f"ruckig cannot plan PTP segment {n + 1}: {result}")


# ---------------------------------------------------------------- the model


@dataclass(frozen=True)
class ControllerMotion:
    """Executed-motion model; ``params`` None: read from ``dyn.desc`` at each run."""

    params: MotionParameters | None = None
    name: str = "controller"
    # a blend's replan: "both" (default): per axis the larger of the two PTPs' synchronous limits;
    # "next": the next PTP's; "own": the axes' own limits (sensitivity studies, README)
    blend_limits: str = "both"

    @classmethod
    def from_description(cls, desc) -> ControllerMotion:
        return cls(motion_parameters(desc))

    # -- accelerations
    def accelerations(self, dyn, points_deg: np.ndarray, acc_percent: np.ndarray,
                      par: MotionParameters, vel_percent: np.ndarray | None = None) -> np.ndarray:
        """Allowed accelerations (S, 6, 2) [deg/s^2] of S segments between points (S + 1, 6):
        [..., 0] accelerating along each axis' motion, [..., 1] braking it; ACC and VEL % per
        segment (S,) scale them by :func:`percent_factors`."""
        share = percent_factors(par, acc_percent, vel_percent)[:, :, None]
        model = getattr(dyn, "model", None)
        if par.acceleration == "planning" or model is None:
            table = par.fallback_acc_deg_s2 * (par.acc_torque_share / 0.5 if model is not None else 1.0)
            return share * np.broadcast_to(table[None, :, None], (len(points_deg) - 1, 6, 2))
        points_deg = np.asarray(points_deg, dtype=float)
        hold, diag = _point_dynamics(dyn, points_deg)
        if par.acceleration == "torque_rotor":  # the motor's rotor seen at the output: J / i^2
            diag = diag + par.rotor_inertia_kgm2[None, :] / par.gear_ratio[None, :] ** 2
        if _COMPILED:
            out = np.empty((len(points_deg) - 1, 6, 2))
            cap = par.acceleration_cap_deg_s2
            _torque_accelerations(np.ascontiguousarray(share[:, :, 0]), hold, diag, par.acc_torque_share,
                                  par.torque_nm, _NO_CAP if cap is None else cap, cap is not None,
                                  par.acceleration == "torque_directional", points_deg, out)
            return out
        top = par.acc_torque_share * par.torque_nm[None, :]

        def allowed(avail, inertia):
            a = np.degrees(np.maximum(avail, 0.1 * top) / inertia)
            return a if par.acceleration_cap_deg_s2 is None else np.minimum(a, par.acceleration_cap_deg_s2)

        if par.acceleration == "torque_directional":
            d = np.sign(np.diff(points_deg, axis=0))  # (S, 6) each axis' direction of motion
            speed_up = allowed(top - d * hold[:-1], diag[:-1])  # near the start point
            brake = allowed(top + d * hold[1:], diag[1:])  # near the end point
            return share * np.stack([speed_up, brake], axis=-1)
        a = allowed(top - np.abs(hold), diag)
        both = np.minimum(a[:-1], a[1:])
        return share * np.stack([both, both], axis=-1)

    # -- one run
    def run(self, dyn, start_deg, segments, tool=None, step: float = 0.004) -> SampledMotion:
        desc, par, start, targets, points, acc = self._inputs(dyn, start_deg, segments)
        return self._sampled(dyn, desc, par, start, targets, points, acc, segments, tool, step)

    def run_shared(self, dyn, start_deg, segments, memo: dict, tool=None,
                   step: float = 0.004) -> SampledMotion:
        """:meth:`run`, remembered in ``memo`` under everything the sampled motion depends on
        once the allowed accelerations are known (:func:`_run_key`): controller variants whose
        constants give the same plans (e.g. ``recorded_vel_acc`` at VEL/ACC 100 %, a capped wrist
        that does not lead, the replan blend on an exact stop) share one run. The motion
        returned is the same object for all of them except for its ``info``'s accelerations,
        which are each variant's own. ``memo`` keeps its last :data:`_MEMO_KEPT` runs."""
        desc, par, start, targets, points, acc = self._inputs(dyn, start_deg, segments)
        key = _run_key(self, desc, par, points, segments, acc, tool, step, self._next_key(dyn, par, segments))
        hit = memo.get(key)
        if hit is None:
            hit = self._sampled(dyn, desc, par, start, targets, points, acc, segments, tool, step)
            if len(memo) >= _MEMO_KEPT:
                memo.pop(next(iter(memo)))
            memo[key] = hit
            return hit  # its info holds this variant's accelerations
        own = acc.max(axis=-1)
        if np.array_equal(own, hit.info["acceleration_deg_s2"]):
            return hit
        return dataclasses.replace(hit, info={**hit.info, "acceleration_deg_s2": own})

    def _inputs(self, dyn, start_deg, segments):
        desc = dyn.desc
        par = self.params if self.params is not None else _parameters_of(desc)
        if not segments:
            raise ValueError("a motion needs at least one PTP segment")
        start = np.asarray(start_deg, dtype=float)
        targets = np.array([np.asarray(s.target_deg, dtype=float) for s in segments])
        points = np.vstack((start, targets))
        acc = self.accelerations(dyn, points, [s.acc_percent for s in segments], par,
                                 [s.vel_percent for s in segments])
        return desc, par, start, targets, points, acc

    def _sampled(self, dyn, desc, par, start, targets, points, acc, segments, tool, step) -> SampledMotion:
        kind, filt = par.setpoint_filter, par.setpoint_filter_s
        if kind == "moving_average_lag" and par.setpoint_filter_lag_s == 0.0:
            kind = "moving_average"  # no lag: the pure average
        raw = kind == "none" or (filt == 0.0 and kind != "moving_average_lag")
        if _compiled_run(desc, par, segments):
            t0, duration, t, q, qd, qdd, switches, plan_s, begins, next_start = self._superposed_compiled(
                desc, par, points, segments, acc, tool, step, kind, raw)
        else:
            t0, duration, t, q, qd, qdd, switches, plan_s, begins, next_start = self._sampled_numpy(
                dyn, desc, par, start, targets, points, acc, segments, tool, step, kind, raw)
        # a segment commands from its start on: the switch time of a blend, the end of the
        # previous plan after an exact stop
        seg_index, limit = np.empty(len(t), dtype=np.int64), np.empty((len(t), 6))
        segments_at(t, np.array(begins, dtype=float), np.array([float(s.vel_percent) for s in segments]),
                    par.speed_deg_s, seg_index, limit)
        return SampledMotion(
            model=self.name, t=t, q=q, qd=qd, qdd=qdd, duration_s=float(duration),
            step_s=float(step), energy_dt_s=float(step), segment=seg_index, speed_limit_deg_s=limit,
            info={"switch_s": switches, "plan_s": plan_s, "planned_end_s": t0,
                  "setpoint_filter_s": filt, "setpoint_filter": kind, "blend": par.blend,
                  "acceleration_deg_s2": acc.max(axis=-1),  # (S, 6): the larger of speeding up, braking
                  # a blended last segment: when the next motion starts (krlopt.motion.timing)
                  "next_start_s": next_start, "next_known": segments[-1].blend_into is not None},
        )

    def _sampled_numpy(self, dyn, desc, par, start, targets, points, acc, segments, tool, step, kind, raw):
        """The blend model's sources (numpy and ruckig) sampled through the setpoint filter:
        the planned end, duration, t, q, qd, qdd, switch times, plans, begins, next motion's start."""
        join = {"superpose": self._superposed, "replan": self._replanned, "quintic": self._quintic}[par.blend]
        sources, t0, switches, plan_s, begins, end_switch = join(desc, points, segments, acc, par, tool, step)
        next_start = None if end_switch is None else \
            self._next_start(dyn, sources, begins[-1], begins[-1] + end_switch, plan_s[-1], targets[-1],
                             segments[-1], par)
        filt = par.setpoint_filter_s
        if raw:
            duration = t0
            t = sample_times(duration, step)
            q, qd, qdd = _sum(sources, start, lambda sp, q0: sp.at(t))
        elif kind == "moving_average":
            duration = t0 + filt
            t = sample_times(duration, step)
            q, qd, qdd = _sum(sources, start, lambda sp, q0: sp.filtered(t, filt, q0))
        else:
            t, q, qd, qdd = _iir(lambda tf, ma: _sum(sources, start, (lambda sp, q0: sp.filtered(tf, ma, q0))
                                                      if ma > 0.0 else (lambda sp, q0: sp.at(tf))),
                                 start, targets[-1], t0, kind, filt,
                                 par.standstill_tolerance_deg, step, par.setpoint_filter_lag_s)
            duration = float(t[-1])
        return t0, duration, t, q, qd, qdd, switches, plan_s, begins, next_start

    def _superposed_compiled(self, desc, par, points, segments, acc, tool, step, kind, raw):
        """:meth:`_superposed` (no speed-limited delay) and its sampling through the setpoint
        filter (``kind``; ``raw``: none) in two compiled passes, the IIR filters' recursion apart:
        the same figures, bit for bit. Returns what :meth:`_sampled_numpy` returns."""
        n_seg = len(segments)
        planner = _planner_of(par.jerk_deg_s3)
        segs = np.array([(_MODES.get(s.approx.mode, -1), s.approx.value, s.approx.blends, s.vel_percent)
                         for s in segments], dtype=float)
        limits = np.empty((n_seg, 5))
        _ptp_limits_kernel(points, acc, par.speed_deg_s, segs[:, 3], planner.jerk, limits)
        paths = np.zeros((n_seg, 5, _PIECES))
        durs = np.zeros(n_seg)
        for n, (moving, speed_up, brake, speed, jerk) in enumerate(limits.tolist()):
            if moving:
                paths[n], durs[n] = planner.path_of(speed_up, brake, speed, jerk, n)
        cdis = any(s.approx.blends and s.approx.mode == "cdis" for s in segments)
        chain, end = _chain_of(desc, tool) if cdis else _NO_CHAIN
        src = np.empty((6, n_seg, 6, _PIECES + 2))
        meta = np.empty(2 * n_seg + 2)
        superposed_sources(paths, durs, limits[:, 0] != 0.0, points, segs, float(par.blend_not_before),
                           float(step), par.speed_deg_s, par.apo_dis_ptp_deg, chain, end, src, meta)
        t_end = float(meta[2 * n_seg])

        def setpoints(times, filt):
            out = np.empty((3, len(times), 6))
            superposed_samples(src, points, np.ascontiguousarray(times, dtype=float), float(filt), out)
            return out[0], out[1], out[2]

        filt = par.setpoint_filter_s
        if raw or kind == "moving_average":
            duration = t_end if raw else t_end + filt
            t = sample_times(duration, step)
            q, qd, qdd = setpoints(t, 0.0 if raw else filt)
        else:
            t, q, qd, qdd = _iir(setpoints, points[0], points[-1], t_end, kind, filt,
                                 par.standstill_tolerance_deg, step, par.setpoint_filter_lag_s)
            duration = float(t[-1])
        meta = meta.tolist()
        switches = [None if x != x else x for x in meta[:n_seg]]  # NaN: none
        begins = meta[n_seg:2 * n_seg]
        end_switch = meta[2 * n_seg + 1]
        next_start = None if end_switch != end_switch else begins[-1] + end_switch
        plan_s = durs.tolist()
        return t_end, duration, t, q, qd, qdd, switches, plan_s, begins, next_start

    def _next_key(self, dyn, par, segments) -> tuple | None:
        """What :meth:`_next_start` reads besides the run itself: the motion a blended end runs
        into and, where its start waits for the speed limits, this variant's accelerations for it
        (two variants may plan the move alike and the next motion not)."""
        into = segments[-1].blend_into
        nxt = into.segment if into is not None else None
        if nxt is None:
            return None if into is None else ("unresolved",)
        key = (_bytes(np.asarray(nxt.target_deg, dtype=float)), nxt.vel_percent, nxt.acc_percent)
        if par.blend == "superpose" and par.blend_within_speed_limits:
            goal = np.asarray(nxt.target_deg, dtype=float)
            here = np.asarray(segments[-1].target_deg, dtype=float)
            acc = self.accelerations(dyn, np.vstack((here, goal)), [nxt.acc_percent], par, [nxt.vel_percent])
            key += (_bytes(acc),)
        return key

    def _next_start(self, dyn, sources, begin: float, switch: float, dur: float, target, seg: PtpSegment,
                    par: MotionParameters) -> float:
        """When the motion after the last segment starts [s], that segment blending into it at
        ``switch`` (absolute): later by the speed-limited blend's delay when the next PTP is known
        (superposed blends with ``blend_within_speed_limits``); the next motion is never run."""
        nxt = seg.blend_into.segment if seg.blend_into is not None else None
        if nxt is None or par.blend != "superpose" or not par.blend_within_speed_limits:
            return switch
        goal = np.asarray(nxt.target_deg, dtype=float)
        acc = self.accelerations(dyn, np.vstack((target, goal)), [nxt.acc_percent], par, [nxt.vel_percent])
        vmax = par.speed_deg_s * (nxt.vel_percent / 100.0)
        zero = np.zeros(6)
        pieces, plan = _planner_of(par.jerk_deg_s3).plan((np.asarray(target, float), zero, zero), goal, vmax,
                                                      acc[0], 0)
        after = _Setpoint(_with_rest(pieces, plan, goal))
        return switch + _speed_delay((sources[-1][0], begin + dur, seg.vel_percent), after, plan, switch,
                                     par.speed_deg_s, nxt.vel_percent)

    def _replanned(self, desc, points, segments, acc, par, tool, step):
        """Blend = ruckig's replan from the moving state at the switch: ONE joined setpoint."""
        targets = points[1:]
        planner = _planner_of(par.jerk_deg_s3)
        sync = None
        zero = np.zeros(6)
        parts = []
        state = (points[0], zero, zero)
        t0 = 0.0
        switches, plan_s, begins = [], [], []
        end_switch = None  # the last segment's local switch time when it blends (into a next motion)
        for n, seg in enumerate(segments):
            begins.append(t0)
            vmax = par.speed_deg_s * (seg.vel_percent / 100.0)
            prev, sync = sync, planner.synchronous_limits(points[n], targets[n], vmax, acc[n].min(axis=-1))
            replan = None
            if prev is not None and self.blend_limits == "both":  # either PTP's synchronous limits
                replan = tuple(np.maximum(a, b) for a, b in zip(prev, sync, strict=True))
            elif prev is not None and self.blend_limits == "next":
                replan = sync
            pieces, dur = planner.plan(state, targets[n], vmax, acc[n], n, replan)
            plan_s.append(dur)
            if n == len(segments) - 1 and seg.approx.blends and dur > 0.0:
                alone = _Setpoint(_with_rest(pieces, dur, targets[n]))
                end_switch = self._switch_time(desc, alone, dur, targets[n], seg, par, tool, step)
            if n == len(segments) - 1 or not seg.approx.blends or dur == 0.0:
                parts.append((pieces[0] + t0,) + pieces[1:])
                t0 += dur
                state = (targets[n], zero, zero)
                switches.append(None)
                continue
            alone = _Setpoint(_with_rest(pieces, dur, targets[n]))
            ts = self._switch_time(desc, alone, dur, targets[n], seg, par, tool, step)
            cut = (np.minimum(pieces[0], ts),) + pieces[1:]
            parts.append((cut[0] + t0,) + cut[1:])
            p, v, a = alone.at(np.array([ts]))
            state = (p[0], v[0], a[0])
            t0 += ts
            switches.append(t0)
        joined = tuple(np.hstack([part[i] for part in parts]) for i in range(5))
        return [(_Setpoint(_with_rest(joined, t0, targets[-1])), points[0])], t0, switches, plan_s, begins, \
            end_switch

    def _quintic(self, desc, points, segments, acc, par, tool, step):
        """Blend = a quintic per axis from the switch to the first motion's end (krlopt.motion.polyblend)."""
        from .polyblend import quintic_blended

        return quintic_blended(self, _planner_of(par.jerk_deg_s3), _Setpoint, desc, points, segments, acc,
                               par, tool, step)

    def _superposed(self, desc, points, segments, acc, par, tool, step):
        """Blend = superposition: every PTP is its own synchronous rest-to-rest profile, the next
        one starting at the switch time; the setpoint is the sum of their displacements."""
        targets = points[1:]
        planner = _planner_of(par.jerk_deg_s3)
        zero = np.zeros(6)
        sources = []
        t0, end = 0.0, 0.0
        switches, plan_s, begins = [], [], []
        blended_from = None  # (the previous motion's setpoint, its start, its end, its VEL %)
        end_switch = None  # the last segment's local switch time when it blends (into a next motion)
        for n, seg in enumerate(segments):
            vmax = par.speed_deg_s * (seg.vel_percent / 100.0)
            pieces, dur = planner.plan((points[n], zero, zero), targets[n], vmax, acc[n], n)
            plan_s.append(dur)
            alone = _with_rest(pieces, dur, targets[n])
            if blended_from is not None and par.blend_within_speed_limits:
                t0 += _speed_delay(blended_from, _Setpoint(alone), dur, t0, par.speed_deg_s, seg.vel_percent)
                if switches:
                    switches[-1] = t0
            begins.append(t0)
            sources.append((_Setpoint(_with_lead(alone, t0, points[n])), points[n]))
            end = max(end, t0 + dur)
            if n == len(segments) - 1 and seg.approx.blends and dur > 0.0:
                end_switch = self._switch_time(desc, _Setpoint(alone), dur, targets[n], seg, par, tool, step)
            if n == len(segments) - 1 or not seg.approx.blends or dur == 0.0:
                t0 += dur
                switches.append(None)
                blended_from = None
                continue
            ts = self._switch_time(desc, _Setpoint(alone), dur, targets[n], seg, par, tool, step)
            blended_from = (sources[-1][0], t0 + dur, seg.vel_percent)
            t0 += ts
            switches.append(t0)
        return sources, max(end, t0), switches, plan_s, begins, end_switch

    def _switch_time(self, desc, plan, dur, target, seg, par, tool, step) -> float:
        """Local time in the plan (a :class:`_Setpoint`, ``dur`` long) at which the blend starts
        (compiled: :func:`.setpoint_kernels._switch`, the same figures)."""
        earliest = par.blend_not_before * dur
        mode, value = seg.approx.mode, float(seg.approx.value)
        if _COMPILED and mode in _MODES and (mode != "cdis" or desc.has_dh):
            chain, end = _chain_of(desc, tool) if mode == "cdis" else _NO_CHAIN
            return float(_switch(*plan.arrays, float(dur), np.ascontiguousarray(target, dtype=float),
                                 float(par.blend_not_before), float(step), _MODES[mode], value,
                                 float(seg.vel_percent), par.speed_deg_s, par.apo_dis_ptp_deg, chain, end))
        # the crossing is found on at most _SWITCH_POINTS samples and interpolated linearly:
        # the distances are smooth, and the forward kinematics' cost is per call and sample
        points = min(max(int(np.ceil((dur - earliest) / step)), 1), _SWITCH_POINTS) + 1
        grid = np.linspace(earliest, dur, points)
        q, qd, _ = plan.at(grid)
        lead = int(np.argmax(np.abs(target - q[0]) / par.speed_deg_s))
        if mode == "cdis":
            pos = _tcp_positions(desc, np.vstack((q, target[None, :])), tool)
            dist = np.linalg.norm(pos[:-1] - pos[-1], axis=1)
            thr = value
        elif mode == "cptp":  # the leading axis' distance to go against CPTP % of APO_DIS_PTP
            dist = np.abs(q[:, lead] - target[lead])
            thr = value / 100.0 * par.apo_dis_ptp_deg[lead]
        elif mode == "cvel":  # the leading axis' speed below CVEL % of its programmed speed
            dist = np.abs(qd[:, lead])
            thr = value / 100.0 * par.speed_deg_s[lead] * seg.vel_percent / 100.0
        else:
            raise ValueError(f"unknown approximation mode {mode!r}")
        below = np.flatnonzero(dist < thr)
        if below.size == 0:
            return dur
        k = int(below[0])
        if k == 0:
            return float(grid[0])
        d0, d1 = dist[k - 1], dist[k]  # linear interpolation of the crossing
        return float(grid[k - 1] + (grid[k] - grid[k - 1]) * (d0 - thr) / (d0 - d1))


_CHAINS: dict[int, tuple] = {}  # id(desc) -> (desc, its DH chain's constants); see _tcp_positions


def _dh_constants(desc):
    from ..robot.chain import flange_in_dh6

    alpha = np.radians(desc.alpha_deg)
    return (desc.d_m * 1000.0, desc.a_m * 1000.0, np.cos(alpha), np.sin(alpha),
            np.ascontiguousarray(flange_in_dh6(desc), dtype=float))


def _tcp_positions(desc, axes_deg, tool) -> np.ndarray:
    """TCP positions (N, 3) [mm] in ROBROOT for axes (N, 6) [deg]: what
    :func:`krlopt.robot.kinematics.tcp_positions` gives (to rounding), by a compiled pass over
    the DH chain (the C_DIS blend start's distances; the numpy chain's per-call cost was a
    quarter of a run). A robot without a DH table goes through the kinematics module."""
    from ..robot.frames import as_matrix

    if not desc.has_dh:
        from ..robot.kinematics import tcp_positions

        return tcp_positions(desc, axes_deg, tool=tool)
    d_mm, a_mm, ca, sa, flange = _remembered(_CHAINS, desc, _dh_constants)
    theta = np.ascontiguousarray(np.radians(desc.axes_to_dh_deg(axes_deg)), dtype=float)
    end = flange if tool is None else np.ascontiguousarray(flange @ as_matrix(tool), dtype=float)
    out = np.empty((len(theta), 3))
    _dh_positions_kernel(theta, d_mm, a_mm, ca, sa, end, out)
    return out


_COMPILED = True  # False: every run through the numpy path (the tests compare the two)
_NO_CAP = np.full(6, np.inf)


@njit(cache=True)
def _npmax(x, y):
    """np.maximum of two floats (NaN propagates)."""
    if x != x or y != y:
        return np.nan
    return x if x >= y else y


@njit(cache=True)
def _npmin(x, y):
    """np.minimum of two floats (NaN propagates)."""
    if x != x or y != y:
        return np.nan
    return x if x <= y else y


@njit(cache=True)
def _allowed(avail, top, inertia, cap, capped):
    a = _npmax(avail, 0.1 * top) / inertia * (180.0 / np.pi)
    return _npmin(a, cap) if capped else a


@njit(cache=True)
def _torque_accelerations(share, hold, diag, k, torque, cap, capped, directional, points, out):
    """:meth:`ControllerMotion.accelerations` of the torque models in one compiled pass (the
    same operations as its numpy form, in the same order): out (S, 6, 2)."""
    for n in range(out.shape[0]):
        for i in range(6):
            top = k * torque[i]
            if directional:
                x = points[n + 1, i] - points[n, i]
                d = x if x != x else (1.0 if x > 0 else (-1.0 if x < 0 else 0.0))
                up = _allowed(top - d * hold[n, i], top, diag[n, i], cap[i], capped)
                brake = _allowed(top + d * hold[n + 1, i], top, diag[n + 1, i], cap[i], capped)
            else:
                a0 = _allowed(top - np.abs(hold[n, i]), top, diag[n, i], cap[i], capped)
                a1 = _allowed(top - np.abs(hold[n + 1, i]), top, diag[n + 1, i], cap[i], capped)
                up = brake = _npmin(a0, a1)
            out[n, i, 0] = share[n, i] * up
            out[n, i, 1] = share[n, i] * brake
_PLANNERS: dict[bytes, _Planner] = {}  # $AXIS_JERK -> its planner (ruckig's calculate keeps no state)
_NO_CHAIN = (np.zeros((7, 6)), np.eye(4))


def _compiled_run(desc, par, segments) -> bool:
    """Whether a run goes through :meth:`ControllerMotion._superposed_compiled`: a superposed
    blend without speed-limited delay, known approximation modes and, for a C_DIS blend, a DH
    table (the compiled TCP distance)."""
    if not (_COMPILED and par.blend == "superpose" and not par.blend_within_speed_limits):
        return False
    modes = [s.approx.mode for s in segments if s.approx.blends]
    return all(m in _MODES for m in modes) and (desc.has_dh or "cdis" not in modes)


def _planner_of(jerk) -> _Planner:
    jerk = np.asarray(jerk, dtype=float)
    key = jerk.tobytes()
    planner = _PLANNERS.get(key)
    if planner is None:
        if len(_PLANNERS) >= _PARAMS_KEPT:
            _PLANNERS.pop(next(iter(_PLANNERS)))
        planner = _PLANNERS[key] = _Planner(jerk)
    return planner


def _chain_of(desc, tool):
    """The compiled C_DIS distance's constants (:func:`.setpoint_kernels.superposed_sources`):
    the DH angles' sign, offset and theta offset, the chain's d, a [mm], cos and sin alpha (7, 6),
    and the flange (with ``tool``) in DH frame 6;
    kept for the last tool (a frame, not an array) of each description."""
    if tool is None:
        which = None
    elif hasattr(tool, "x"):  # a KUKA frame, by value (it may change in place)
        which = (tool.x, tool.y, tool.z, tool.a, tool.b, tool.c)
    else:  # a matrix
        return _chain_constants(desc, tool)
    hit = _TOOL_CHAINS.get(id(desc))
    if hit is not None and hit[0] is desc and hit[1] == which:
        return hit[2]
    if len(_TOOL_CHAINS) >= _PARAMS_KEPT:
        _TOOL_CHAINS.pop(next(iter(_TOOL_CHAINS)))
    chain = _chain_constants(desc, tool)
    _TOOL_CHAINS[id(desc)] = (desc, which, chain)
    return chain


_TOOL_CHAINS: dict[int, tuple] = {}  # id(desc) -> (desc, the tool's frame, _chain_constants(desc, tool))


def _chain_constants(desc, tool):
    from ..robot.frames import as_matrix

    d_mm, a_mm, ca, sa, flange = _remembered(_CHAINS, desc, _dh_constants)
    end = flange if tool is None else np.ascontiguousarray(flange @ as_matrix(tool), dtype=float)
    sign = desc.sign if desc.dh_sign is None else desc.dh_sign
    offset = desc.offset_deg if desc.dh_offset_deg is None else desc.dh_offset_deg
    chain = np.array([np.broadcast_to(np.asarray(x, dtype=float), (6,))
                      for x in (sign, offset, desc.theta_offset_deg, d_mm, a_mm, ca, sa)])
    return chain, end


_DELAY_STEP_S = 0.001  # the grid on which a speed-limited blend's delay is searched


def _speed_delay(blended_from, nxt, dur: float, t_switch: float, speed, vel_percent) -> float:
    """The least delay [s] (a multiple of _DELAY_STEP_S) of the next motion's start after the
    switch time at which the summed speeds of the motion blended from (its setpoint, absolute
    time, until its end) and the next one (``nxt``, local time, ``dur`` long) stay within each
    axis' speed limit x the larger VEL % of the two (a small tolerance for the grid)."""
    prev, prev_end, prev_vel = blended_from
    limit = speed * max(prev_vel, vel_percent) / 100.0 * (1.0 + 1e-6) + 1e-9
    h = _DELAY_STEP_S
    window = max(prev_end - t_switch, 0.0)
    if window <= 0.0:
        return 0.0
    k_max = int(np.ceil(window / h))
    grid = t_switch + h * np.arange(k_max + 1)
    _, v_prev, _ = prev.at(grid)  # (K + 1, 6)
    local = h * np.arange(min(k_max, int(np.ceil(dur / h))) + 1)
    _, v_next, _ = nxt.at(local)
    for k in range(k_max + 1):  # the next motion starts at grid[k]
        m = min(k_max + 1 - k, len(local))
        if np.all(np.abs(v_prev[k:k + m] + v_next[:m]) <= limit):
            return h * k
    return h * k_max


def power_timed_duration(dyn, run: SampledMotion, share: float) -> float:
    """A move's duration as the thesis timed its measurements (6.2): between the first and the
    last crossing of ``share`` x the peak by the summed mechanical power |sum_i tau_i qd_i|
    (rigid or with friction, as ``dyn``). The calibration's measurement model, not the motion's
    own ``duration_s`` (start to standstill)."""
    q, qd, qdd = np.radians(run.q), np.radians(run.qd), np.radians(run.qdd)
    return threshold_timed(run.t, (dyn.torques(q, qd, qdd) * qd).sum(axis=1), share)


def threshold_timed(t: np.ndarray, power_w: np.ndarray, share: float) -> float:
    """Time between the first and the last sample where |power_w| (N,) exceeds ``share`` x its
    peak (0 when it never does)."""
    p = np.abs(power_w)
    above = np.flatnonzero(p > share * p.max())
    return float(t[above[-1]] - t[above[0]]) if above.size else 0.0
