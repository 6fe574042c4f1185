"""Least-squares fit of the controller model's free constants to recorded runs.

The model is :class:`krlopt.motion.controller.ControllerMotion` with the description's
``[motion]``; the fitted constants (:data:`FITTED`) replace their values, everything else stays
as the base description says. Per recorded run the model runs the program's PTP segments (VEL,
ACC, blends as written) from the recorded start; its axis angles and speeds are compared with the
recorded ones sample by sample, the model shifted in time by one offset per run (the recording
does not say when the controller started; the offsets are fitted too and not reported as
constants). ``scipy.optimize.least_squares`` (trust region, bounds) minimises the sum of squares;
the structural choices the trace can tell apart (the filter's form, and the blend where a run
blends) are fitted each and the best is kept; so is which axis group leads (the first fit is
repeated with each group out of the lead). Uncertainties are one standard deviation from the
Jacobian at the solution, cov = s^2 (J^T J)^-1 with s^2 the residual variance. A constant the
recordings bound from below only is written as the median of the description's prior for it
(its own estimate, with the uncertainty its [calibration_prior] states) given that bound
(:func:`one_sided`), both ends going into the variant set (:mod:`.narrow`).

Joint friction (Coulomb and viscous per axis) is fitted separately and linearly where torques
were recorded: measured torque minus the rigid-body model's (RNEA on the recorded angles, speeds
and accelerations, with the run's load) against tanh(qd / v_s) and qd, on the moving samples
(friction as a term after the RNEA, interface I2).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares, lsq_linear
from threadpoolctl import threadpool_limits

from ..motion.controller import BLENDS, ControllerMotion, motion_parameters
from .recording import ARRIVE_DEG, DEPART_DEG, Recorded, Window, find_windows

SPEED_WEIGHT_S = 0.02  # a speed residual of 1 deg/s weighs as 0.02 deg of position
DURATION_WEIGHT_DEG_S = 2000.0  # a run's duration (departure to arrival) 1 ms off weighs as 2 deg
FORMS = ("moving_average", "first_order", "second_order", "moving_average_lag")
LAG_BOUNDS_S = (0.0, 0.3)  # the lag after the moving average ("moving_average_lag")
CAP_BOUNDS = (5.0, 2.0e5)  # deg/s^2
MIN_SPEED_FRICTION_DEG_S = 1.0  # friction is fitted on samples faster than this
# robust loss: a blend contour the model family does not have must not drag the timing constants
LOSS, LOSS_SCALE_DEG = "soft_l1", 0.05
# the wrist's accelerations are capped per axis (the torque law over the link inertia allows
# 10^4 deg/s^2 and more there: rotor inertias are not published); the main axes follow the torque
# share k (an axis group), their caps stay the base's
CAP_AXES = (3, 4, 5)
# the jerk is machine data ($AXIS_JERK); with the filter's length it is not told apart on a few
# moves (a moving average of T and jerk ramps of T shape a profile alike), so it is kept
FIT_JERK = False
FULL_NFEV, SHORT_NFEV = 60, 12  # evaluations: the first and the best structure / the others
CLOSE = 1.5  # structures whose short search ends within this factor of the best cost are refined
# a superposed blend is fitted and written with the physical rule that the controller never
# commands an axis beyond its speed limit (the next motion starts later where the sum would)


@dataclass
class Constant:
    """One fitted constant: its value, one standard deviation (None: not determined by the data,
    the value is then a bound), and where it goes in the description."""

    name: str
    value: float
    sigma: float | None
    unit: str
    note: str = ""


@dataclass
class RunResidual:
    """How well the fitted model meets one recorded run."""

    label: str
    recording: str
    rms_deg: float  # position residual, all axes
    max_deg: float
    rms_speed_deg_s: float
    duration_measured_s: float  # departure to arrival (DEPART/ARRIVE thresholds)
    duration_model_s: float
    torque_rms_nm: list | None = None  # per axis, after the friction fit


@dataclass
class CalibrationResult:
    """The fitted [motion] and [friction] tables, each constant with its uncertainty, the
    residuals per run, and how each structural alternative fitted (cost)."""

    motion: dict
    friction: dict | None
    constants: list[Constant]
    residuals: list[RunResidual]
    alternatives: dict
    cost: float
    samples: int
    sources: list[str]
    fitted: list = field(default_factory=list, repr=False)  # (recording, window, run, model run, shift)
    cases: list = field(default_factory=list, repr=False)  # the fitted cases and their time shifts
    shifts: list = field(default_factory=list, repr=False)
    # constants the recordings bound from below only: (name, [motion] key, axis or None, the value
    # written (the description's, clipped to the bound), the other end of what fits alike, the bound)
    open_constants: list = field(default_factory=list)

    @property
    def rms_deg(self) -> float:
        return float(np.sqrt(np.mean([r.rms_deg ** 2 for r in self.residuals])))


@dataclass
class _Case:
    rec: Recorded
    run: object
    win: Window
    dyn: object
    start: np.ndarray
    measured_s: float  # from the departure sample to the arrival (ARRIVE_DEG), interpolated


def cases_of(recordings_and_runs, desc) -> list[_Case]:
    """Pair each recorded run with its window in its recording (runs that do not move dropped)."""
    from ..robot.dynamics import build_dynamics

    out = []
    for rec, runs in recordings_and_runs:
        for run, win in zip(runs, find_windows(rec, runs), strict=True):
            if win is None:
                continue
            dyn = build_dynamics(desc, payload=run.load, friction=False)
            start = rec.q_deg[0] if run.start is None else np.asarray(run.start, float)
            sl = slice(win.first, win.last + 1)
            end = run.segments[-1].target_deg
            measured = _arrival(rec.t[sl], rec.q_deg[sl], end) - rec.t[win.depart]
            out.append(_Case(rec, run, win, dyn, start, measured))
    if not out:
        from ..errors import KrlDataError

        raise KrlDataError("no run of the program moves in the recording (every target is where the "
                           "robot stands)", recordings_and_runs[0][0].path if recordings_and_runs else None)
    return out


def _arrival(t, q, target) -> float:
    """When q (N, 6) comes within ARRIVE_DEG of ``target`` (6,) for good, interpolated [s]: the
    standstill as the model's ``duration_s`` has it (measured against the last sample instead, a
    filter's tail that ends within the tolerance would count as arrived 0.01 deg early)."""
    dev = np.abs(q - np.asarray(target, float)).max(axis=1)
    away = np.flatnonzero(dev >= ARRIVE_DEG)
    if away.size == 0:
        return float(t[0])
    k = int(away[-1])
    if k + 1 >= len(t):
        return float(t[-1])
    d0, d1 = dev[k], dev[k + 1]
    return float(t[k] + (t[k + 1] - t[k]) * (d0 - ARRIVE_DEG) / (d0 - d1))


def _departure(t, q) -> float:
    """When q (N, 6) first leaves its first sample by DEPART_DEG, interpolated [s]."""
    dev = np.abs(q - q[0]).max(axis=1)
    away = np.flatnonzero(dev > DEPART_DEG)
    if away.size == 0 or away[0] == 0:
        return float(t[0])
    k = int(away[0])
    d0, d1 = dev[k - 1], dev[k]
    return float(t[k - 1] + (t[k] - t[k - 1]) * (DEPART_DEG - d0) / (d1 - d0))


class _Problem:
    """The parameter vector of one structural choice and its residuals."""

    def __init__(self, cases, base_par, form, blend, fit_blend):
        self.cases, self.base, self.form, self.blend, self.fit_blend = cases, base_par, form, blend, fit_blend
        self.jerk0 = np.asarray(base_par.jerk_deg_s3, float)
        names = ["acc_torque_share"] + [f"acceleration_cap_deg_s2[A{i + 1}]" for i in CAP_AXES] + \
            ["setpoint_filter_s"] + (["jerk_scale"] if FIT_JERK else []) \
            + (["blend_not_before"] if fit_blend else []) \
            + (["setpoint_filter_lag_s"] if form == "moving_average_lag" else [])
        self.caps0 = None if base_par.acceleration_cap_deg_s2 is None else \
            np.asarray(base_par.acceleration_cap_deg_s2, float)
        self.names = names
        self.n_const = len(names)

    def params(self, x):
        nc = len(CAP_AXES)
        at = {name: n for n, name in enumerate(self.names)}
        k, filt = x[0], x[1 + nc]
        js = x[at["jerk_scale"]] if FIT_JERK else 1.0
        caps = np.full(6, np.inf) if self.caps0 is None else self.caps0.copy()
        caps[list(CAP_AXES)] = np.exp(x[1:1 + nc])
        half = x[at["blend_not_before"]] if self.fit_blend else self.base.blend_not_before
        lag = x[at["setpoint_filter_lag_s"]] if "setpoint_filter_lag_s" in at else 0.0
        return dataclasses.replace(self.base, acc_torque_share=float(k), acceleration_cap_deg_s2=caps,
                                   setpoint_filter_lag_s=float(lag),
                                   setpoint_filter_s=float(filt), jerk_deg_s3=self.jerk0 * js,
                                   blend_not_before=float(half), setpoint_filter=self.form, blend=self.blend,
                                   blend_within_speed_limits=True)

    def simulate(self, par, case):
        return ControllerMotion(par).run(case.dyn, case.start, list(case.run.segments), tool=case.run.tool,
                                         step=case.rec.dt)

    def model_depart(self, run) -> float:
        away = np.flatnonzero(np.abs(run.q - run.q[0]).max(axis=1) > DEPART_DEG)
        return float(run.t[away[0]]) if away.size else 0.0

    def residual_of(self, par, case, shift, motion=None):
        rec, win = case.rec, case.win
        m = motion if motion is not None else self.simulate(par, case)
        sl = slice(win.first, win.last + 1)
        tm = rec.t[sl] - rec.t[win.depart] + shift
        q = np.column_stack([np.interp(tm, m.t, m.q[:, j], left=m.q[0, j], right=m.q[-1, j])
                             for j in range(6)])
        qd = np.column_stack([np.interp(tm, m.t, m.qd[:, j], left=0.0, right=0.0) for j in range(6)])
        dur = DURATION_WEIGHT_DEG_S * (m.duration_s - shift - case.measured_s)
        return np.concatenate(((rec.q_deg[sl] - q).ravel(), SPEED_WEIGHT_S * (rec.qd_deg[sl] - qd).ravel(),
                               [dur])), m

    def residuals(self, x):
        par = self.params(x)
        shifts = x[self.n_const:]
        return np.concatenate([self.residual_of(par, c, s)[0]
                               for c, s in zip(self.cases, shifts, strict=True)])

    def start(self, desc):
        """x0, bounds: the base's constants, caps just under the base's torque-law accelerations."""
        base = self.base
        uncapped = dataclasses.replace(base, acceleration_cap_deg_s2=None)
        top = np.zeros(6)
        for c in self.cases:
            points = np.vstack([c.start] + [s.target_deg for s in c.run.segments])
            acc = ControllerMotion(uncapped).accelerations(c.dyn, points,
                                                           [s.acc_percent for s in c.run.segments],
                                                           uncapped)
            top = np.maximum(top, acc.max(axis=(0, 2)))
        # a cap far above what the axis can use has no gradient: start at most at 1.5 x the
        # description's planning accelerations, where a limited axis (the wrist) leads
        plan = np.asarray(desc.planning_acceleration_deg_s2, float)
        caps0 = np.clip(np.minimum(0.8 * top, 1.5 * plan), CAP_BOUNDS[0] * 2, CAP_BOUNDS[1] / 2)
        caps0 = caps0[list(CAP_AXES)]
        nc = len(CAP_AXES)
        x0 = [base.acc_torque_share, *np.log(caps0), max(base.setpoint_filter_s, 0.02)] + [1.0] * FIT_JERK
        lo = [0.05, *[np.log(CAP_BOUNDS[0])] * nc, 0.0] + [0.2] * FIT_JERK
        hi = [1.0, *[np.log(CAP_BOUNDS[1])] * nc, 0.6] + [3.0] * FIT_JERK
        if self.fit_blend:
            x0.append(base.blend_not_before)
            lo.append(0.0)
            hi.append(0.95)
        if "setpoint_filter_lag_s" in self.names:  # the base's mean delay T / 2, a fifth of T in the lag
            x0[1 + nc] = 0.6 * max(base.setpoint_filter_s, 0.02)
            x0.append(0.2 * max(base.setpoint_filter_s, 0.02))
            lo.append(LAG_BOUNDS_S[0])
            hi.append(LAG_BOUNDS_S[1])
        par = self.params(np.array(x0 + [0.0] * len(self.cases)))
        shifts = [self.model_depart(self.simulate(par, c)) for c in self.cases]
        x0 += shifts
        lo += [max(s - 0.4, 0.0) for s in shifts]
        hi += [s + 0.4 for s in shifts]
        self.bounds = (np.array(lo), np.array(hi))
        self.x0 = np.array(x0)
        return np.array(x0), self.bounds

    def start_bounds(self):
        """(x0, bounds) of the last :meth:`start`."""
        return self.x0, self.bounds

    def recorded_caps(self) -> np.ndarray:
        """log of each capped axis' largest recorded |acceleration| over the fitted windows (the
        zero-phase filtered one): the slowest cap consistent with what the axis did. Over the runs
        that stop exactly where there are any: a blend's contour is not held to the caps."""
        peak = np.zeros(6)
        for c in [c for c in self.cases if not c.run.blended] or self.cases:
            sl = slice(c.win.first, c.win.last + 1)
            peak = np.maximum(peak, np.abs(c.rec.qdd_deg[sl]).max(axis=0))
        return np.log(np.clip(peak[list(CAP_AXES)], 2 * CAP_BOUNDS[0], CAP_BOUNDS[1] / 2))


def _uncertainty(res) -> np.ndarray:
    """One standard deviation per parameter from the Jacobian (inf where it says nothing)."""
    jac = res.jac
    m, n = jac.shape
    s2 = 2.0 * res.cost / max(m - n, 1)
    jtj = jac.T @ jac
    scale = np.sqrt(np.maximum(np.diag(jtj), 1e-300))
    norm = jtj / np.outer(scale, scale)
    sigma = np.full(n, np.inf)
    ok = np.diag(jtj) > 1e-12 * np.max(np.diag(jtj))
    if ok.any():
        cov = np.linalg.pinv(norm[np.ix_(ok, ok)], rcond=1e-10) / np.outer(scale[ok], scale[ok])
        sigma[ok] = np.sqrt(np.maximum(np.diag(cov), 0.0) * s2)
    return sigma


def _solve(prob, x0, bounds, nfev):
    x0 = np.clip(x0, bounds[0], bounds[1])
    return least_squares(prob.residuals, x0, bounds=bounds, diff_step=1e-3, x_scale="jac", loss=LOSS,
                         f_scale=LOSS_SCALE_DEG, max_nfev=nfev, method="trf", ftol=1e-6, xtol=1e-6)


def fit_motion(cases, desc, forms=FORMS, blends=None):
    """Fit the structural choices; return (best problem, its least-squares result, cost by choice).

    In two stages: with the base's filter form every blend (the base's own first, fully; every
    other from its optimum with a short search), then with the best blend every other form (short
    searches from there); the best choice is then refined. Six fits, not one per pair."""
    base = motion_parameters(desc)
    blended = any(c.run.blended for c in cases)
    blends = blends or (BLENDS if blended else (base.blend,))
    first_form = base.setpoint_filter if base.setpoint_filter in forms else forms[0]
    first_blend = base.blend if base.blend in blends else blends[0]
    costs, found = {}, []
    start = None  # (problem, x) the short searches start from

    def fit(form, blend, nfev):
        nonlocal start
        prob = _Problem(cases, base, form, blend, blended)
        x0, bounds = prob.start(desc)
        if start is not None:  # from the reference optimum, constant by constant
            x0 = _transfer(*start, prob, x0)
        res = _solve(prob, x0, bounds, nfev)
        costs[f"{form}/{blend}"] = float(2.0 * res.cost)
        found.append((res.cost, len(found), prob, res, bounds))
        return prob, res

    prob, res = fit(first_form, first_blend, FULL_NFEV)
    res = _other_leaders(prob, res, found, costs)
    start = (prob, res.x)
    for blend in blends:
        if blend != first_blend:
            fit(first_form, blend, SHORT_NFEV)
    _, _, prob, res, _ = min(found, key=lambda f: (f[0], f[1]))
    start = (prob, res.x)
    for form in forms:
        if form != first_form:
            fit(form, prob.blend, SHORT_NFEV)
    # a short search does not tell apart choices that close: each is refined, the best kept
    least = min(f[0] for f in found)
    for k, (cost, n, prob, res, bounds) in enumerate(found):
        if n != 0 and cost <= CLOSE * least:
            res = _solve(prob, res.x, bounds, FULL_NFEV)
            costs[f"{prob.form}/{prob.blend}"] = float(2.0 * res.cost)
            found[k] = (res.cost, n, prob, res, bounds)
    _, _, prob, res, _ = min(found, key=lambda f: (f[0], f[1]))
    return prob, res, costs


def _other_leaders(prob, res, found, costs):
    """The first fit again from its optimum with the other axis group leading: the share at its top
    (no main axis limits a run) and the wrist caps at theirs (no wrist axis does). A recording can
    let a main axis at some share and a wrist axis at some cap give a run nearly the same path
    acceleration (the synchronous profile scales every axis alike), and the trust region keeps
    whichever leads at its start; the lower cost is kept. The first entry of ``found`` is replaced.

    A third start is the fresh one with each wrist cap at the largest acceleration its axis was
    recorded to use in the runs that stop exactly: a wrist much slower than the description's
    estimates is otherwise fitted from caps far above it, where a cap that does not lead has no
    gradient, and the trust region stretched the setpoint filter to its bound instead (a wrist at
    150/130/220 deg/s^2: 0.73 deg RMS, filter 0.6 s, 0 of 8 unseen programs held; from the
    recorded caps 0.004 deg, caps 149.8/129.9, 7 of 8)."""
    x0, bounds = prob.start_bounds()
    best = res
    nc = len(CAP_AXES)
    starts = []
    for top in ([0], list(range(1, 1 + nc))):
        x = res.x.copy()
        x[top] = bounds[1][top]
        starts.append(x)
    slow = x0.copy()
    slow[1:1 + nc] = prob.recorded_caps()
    starts.append(slow)
    for x in starts:
        alt = _solve(prob, x, bounds, FULL_NFEV)
        if alt.cost < best.cost * (1 - 1e-6):
            best = alt
    if best is not res:
        cost, n, p, _, b = found[0]
        found[0] = (best.cost, n, p, best, b)
        costs[f"{prob.form}/{prob.blend}"] = float(2.0 * best.cost)
    return best


def _transfer(prev, x_prev, prob, x0):
    """x0 of ``prob`` with the constants it shares with ``prev`` (and the time shifts) from x_prev."""
    x = x0.copy()
    at = {name: n for n, name in enumerate(prev.names)}
    for n, name in enumerate(prob.names):
        if name in at:
            x[n] = x_prev[at[name]]
    x[prob.n_const:] = x_prev[prev.n_const:]
    if "setpoint_filter_lag_s" in prob.names and "setpoint_filter_s" in at \
            and "setpoint_filter_lag_s" not in at:  # the same mean delay T / 2, a fifth of T in the lag
        filt = x_prev[at["setpoint_filter_s"]]
        x[prob.names.index("setpoint_filter_s")] = 0.6 * filt
        x[prob.names.index("setpoint_filter_lag_s")] = 0.2 * filt
    return x


def fit_friction(cases, desc):
    """Coulomb [Nm] and viscous [Nm s/rad] per axis with their standard deviations, or None when no
    torque was recorded; also the torque residual RMS per axis and case."""
    from ..robot.friction import DEFAULT_SIGN_SPEED, load_friction

    base = load_friction(desc)
    vs = base.sign_speed_rad_s if base is not None else DEFAULT_SIGN_SPEED
    rows = {i: ([], [], []) for i in range(6)}  # qd, residual torque, case index
    for n, c in enumerate(cases):
        rec, win = c.rec, c.win
        sl = slice(win.first, win.last + 1)
        q, qd, qdd = (np.radians(a[sl]) for a in (rec.q_deg, rec.qd_deg, rec.qdd_deg))
        rigid = c.dyn.torques(q, qd, qdd)
        for i in range(6):
            tau = rec.tau_nm[sl, i]
            use = np.isfinite(tau) & (np.abs(np.degrees(qd[:, i])) > MIN_SPEED_FRICTION_DEG_S)
            rows[i][0].append(qd[use, i])
            rows[i][1].append(tau[use] - rigid[use, i])
            rows[i][2].append(np.full(int(use.sum()), n))
    coulomb, viscous, sc, sv = (np.full(6, np.nan) for _ in range(4))
    rms = np.full((len(cases), 6), np.nan)
    for i in range(6):
        qd, r, idx = (np.concatenate(x) for x in rows[i])
        if len(qd) < 20:
            continue
        basis = np.column_stack((np.tanh(qd / vs), qd))
        res = lsq_linear(basis, r, bounds=([0.0, 0.0], [np.inf, np.inf]))
        coulomb[i], viscous[i] = res.x
        e = basis @ res.x - r
        s2 = float(e @ e) / max(len(r) - 2, 1)
        sc[i], sv[i] = np.sqrt(np.diag(np.linalg.pinv(basis.T @ basis)) * s2)
        for n in range(len(cases)):
            if np.any(idx == n):
                rms[n, i] = float(np.sqrt(np.mean(e[idx == n] ** 2)))
    if np.all(np.isnan(coulomb)):
        return None
    return coulomb, viscous, sc, sv, vs, rms


def calibrate(recordings_and_runs, desc, forms=FORMS, blends=None) -> CalibrationResult:
    """Fit the controller model and the friction of ``desc`` to ``[(Recorded, runs), ...]``."""
    cases = cases_of(recordings_and_runs, desc)
    # one BLAS thread (as the pipeline's workers): the trust region's SVD of the tall Jacobian is
    # faster so on a shared machine, and its sums do not depend on the thread count
    with threadpool_limits(limits=1, user_api="blas"):
        prob, res, costs = fit_motion(cases, desc, forms, blends)
        x, sigma = res.x, _uncertainty(res)
    par = prob.params(x)
    constants = [Constant("setpoint_filter", 0.0, None, "", f"form: {par.setpoint_filter}"),
                 Constant("blend", 0.0, None, "", f"structure: {par.blend}" if prob.fit_blend
                          else f"{par.blend} (kept: no blended run recorded)")]
    share, open_constants = float(x[0]), []
    if np.isfinite(sigma[0]):
        constants.append(Constant("acc_torque_share", share, float(sigma[0]), ""))
    else:  # one-sided: every share above the bound fits alike; written: the prior's median above it
        bound, note = _share_bound(prob, x)
        share, note = one_sided(prob.base.acc_torque_share, bound, share, note, "{:.4g}",
                                log_sigma=prior_sigma(desc, "acc_torque_share_log_sigma"))
        x = x.copy()
        x[0] = share
        par = prob.params(x)
        constants.append(Constant("acc_torque_share", share, float(sigma[0]), "", note))
        open_constants.append(("acc_torque_share", "acc_torque_share", None, share, 1.0,
                               share if bound is None else bound))
    # caps: per axis; where the data cannot see one (it never limits the path), the value written
    # is the least it must be: the largest acceleration that axis used in the fit
    used = np.zeros(6)
    fitted = []
    residuals = []
    for c, shift in zip(cases, x[prob.n_const:], strict=True):
        r, m = prob.residual_of(par, c, shift)
        fitted.append((c.rec, c.win, c.run, m, shift))
        points = np.vstack([c.start] + [s.target_deg for s in c.run.segments])
        dist = np.abs(np.diff(points, axis=0))
        allowed = m.info["acceleration_deg_s2"]
        with np.errstate(divide="ignore", invalid="ignore"):
            path = np.where(dist > 1e-9, allowed / dist, np.inf).min(axis=1)
        used = np.maximum(used, (path[:, None] * dist).max(axis=0))
        n = (c.win.last - c.win.first + 1) * 6
        pos, spd = r[:n], r[n:2 * n] / SPEED_WEIGHT_S
        residuals.append(RunResidual(
            c.run.label, c.rec.path, float(np.sqrt(np.mean(pos ** 2))), float(np.abs(pos).max()),
            float(np.sqrt(np.mean(spd ** 2))), float(c.measured_s), m.duration_s - float(shift)))
    nc = len(CAP_AXES)
    caps = np.asarray(par.acceleration_cap_deg_s2, float).copy()
    seen = {i: float(caps[i]) for n, i in enumerate(CAP_AXES)
            if np.isfinite(sigma[1 + n]) and sigma[1 + n] < 1.0}
    for n, i in enumerate(CAP_AXES):
        if i in seen:  # within a factor e
            constants.append(Constant(f"acceleration_cap_deg_s2[A{i + 1}]", float(caps[i]),
                                      float(caps[i] * sigma[1 + n]), "deg/s^2"))
        else:  # not seen: at least what the axis used; written: the estimate's median above that
            bound = max(float(used[i]), CAP_BOUNDS[0])
            caps[i], note = one_sided(cap_prior(desc, prob.base, i, seen), bound, bound,
                                      f"not seen: it never limited a recorded motion; at least {bound:.1f}, "
                                      "the largest acceleration the axis used (a lower bound)", "{:.1f}",
                                      "the description's estimate (its [motion] cap, else its [planning] "
                                      "acceleration) scaled as the seen caps of A4-A6 compare with theirs"
                                      if seen else "the description's estimate (its [motion] cap, else its "
                                      "[planning] acceleration)",
                                      log_sigma=prior_sigma(desc, "acceleration_cap_log_sigma"))
            open_constants.append((f"acceleration_cap_deg_s2[A{i + 1}]", "acceleration_cap_deg_s2", i,
                                   float(caps[i]), float("inf"), bound))
            constants.append(Constant(f"acceleration_cap_deg_s2[A{i + 1}]", float(caps[i]), None, "deg/s^2",
                                      note))
    constants.append(Constant("setpoint_filter_s", float(x[1 + nc]), float(sigma[1 + nc]), "s"))
    at = {name: n for n, name in enumerate(prob.names)}
    if "setpoint_filter_lag_s" in at:
        j = at["setpoint_filter_lag_s"]
        constants.append(Constant("setpoint_filter_lag_s", float(x[j]), float(sigma[j]), "s",
                                  "the first-order lag after the moving average"))
    if FIT_JERK:
        j = at["jerk_scale"]
        constants.append(Constant("jerk_scale", float(x[j]), float(sigma[j]), "x $AXIS_JERK"))
    if prob.fit_blend:
        j = at["blend_not_before"]
        constants.append(Constant("blend_not_before", float(x[j]), float(sigma[j]), "of the motion's time"))
    motion = {"acc_torque_share": round(float(share), 5),
              "acceleration_cap_deg_s2": [round(float(v), 2) if np.isfinite(v) else float(v) for v in caps],
              "setpoint_filter": par.setpoint_filter,
              "setpoint_filter_s": round(float(par.setpoint_filter_s), 5),
              **({"setpoint_filter_lag_s": round(float(par.setpoint_filter_lag_s), 5)}
                 if par.setpoint_filter == "moving_average_lag" else {}),
              "jerk_deg_s3": [round(float(v), 1) for v in par.jerk_deg_s3],
              "blend": par.blend, "blend_not_before": round(float(par.blend_not_before), 4),
              "blend_within_speed_limits": True}
    friction = None
    fr = fit_friction(cases, desc)
    if fr is not None:
        coulomb, viscous, sc, sv, vs, rms = fr
        known = ~np.isnan(coulomb)
        base = desc.raw.get("friction", {})
        c0 = np.asarray(base.get("coulomb_nm", [0.0] * 6), float)
        v0 = np.asarray(base.get("viscous_nms", [0.0] * 6), float)
        coulomb, viscous = np.where(known, coulomb, c0), np.where(known, viscous, v0)
        friction = {"coulomb_nm": [round(float(v), 3) for v in coulomb],
                    "viscous_nms": [round(float(v), 3) for v in viscous],
                    "static_nm": [0.0] * 6, "sign_speed_rad_s": vs}
        for i in range(6):
            note = "" if known[i] else "no torque recorded: the base's value"
            constants.append(Constant(f"coulomb_nm[A{i + 1}]", float(coulomb[i]),
                                      None if not known[i] else float(sc[i]), "Nm", note))
            constants.append(Constant(f"viscous_nms[A{i + 1}]", float(viscous[i]),
                                      None if not known[i] else float(sv[i]), "Nm s/rad", note))
        for r, row in zip(residuals, rms, strict=True):
            r.torque_rms_nm = [None if np.isnan(v) else round(float(v), 2) for v in row]
    sources = sorted({c.rec.path for c in cases})
    return CalibrationResult(motion, friction, constants, residuals, costs, float(2.0 * res.cost),
                             int(res.fun.size), sources, fitted, cases, list(x[prob.n_const:]),
                             open_constants)


def one_sided(prior, bound, fallback, note, form, what="the description's value",
              log_sigma=None) -> tuple[float, str]:
    """The value written for a constant the recordings bound from below only: the median of the
    description's prior for it given the bound, the forecast's best estimate where the data cannot
    tell (the bound itself is biased: the truth lies above it by however much the constant missed
    limiting a recorded run). The prior is log-normal about the description's own estimate
    (``prior``; ``what`` says which) with ``log_sigma`` (the description's [calibration_prior]),
    truncated at the bound (:func:`truncated_median`); the median, not the mean, as a forecast's
    duration is monotone in the constant: it is then as likely too long as too short. Without a
    ``log_sigma`` the prior clipped to the bound. (value, note with what was written and why.)
    ``bound`` None: the data bounds it nowhere; the prior, else ``fallback``."""
    known = prior is not None and np.isfinite(prior) and prior > 0
    if bound is None:
        value = float(prior) if known else float(fallback)
        return value, note + f"; written {form.format(value)}, {what}"
    if known and log_sigma:
        value = truncated_median(prior, log_sigma, bound)
        return value, note + (f"; written {form.format(value)}, the median of {what} ({form.format(prior)}, "
                              f"log-normal, sigma {log_sigma:g} in log: [calibration_prior]) given that "
                              "bound; the variants bound_... and open_... run both ends")
    if known and prior > bound:
        return float(prior), note + (f"; written {form.format(prior)}, {what} (inside what fits alike); "
                                     "the variants bound_... and open_... run both ends")
    below = "none" if prior is None else form.format(prior)
    return float(bound), note + (f"; written at that bound ({what}, {below}, lies below it), the variant "
                                 "open_... runs the other end")


def truncated_median(center, log_sigma, bound) -> float:
    """The median of a log-normal (median ``center``, ``log_sigma`` in log) given that it is at
    least ``bound``: where the prior's mass above the bound halves (far in the tail, where the
    survival function underflows, by its logarithm: the median then lies within ln 2 / z of z)."""
    from scipy.optimize import brentq
    from scipy.stats import norm

    z = (np.log(bound) - np.log(center)) / log_sigma
    if z < 5.0:
        x = norm.isf(0.5 * norm.sf(z))
    else:
        x = brentq(lambda y: norm.logsf(y) - norm.logsf(z) + np.log(2.0), z, z + 1.0, xtol=1e-12)
    return float(max(center * np.exp(log_sigma * x), bound))


def prior_sigma(desc, key) -> float | None:
    """The description's uncertainty of its own estimate of a constant ([calibration_prior]
    ``key``, one standard deviation in log), or None where it states none."""
    value = desc.raw.get("calibration_prior", {}).get(key)
    if value is None:
        return None
    if not (isinstance(value, int | float) and 0 < value < 5):
        from ..errors import RobotError

        raise RobotError(f"{desc.path}: [calibration_prior] {key} = {value!r}: one standard deviation in "
                         "log, a number in (0, 5)")
    return float(value)


def cap_prior(desc, base, axis, seen=None) -> float | None:
    """The description's own estimate of an axis' acceleration cap: its [motion] cap where it has
    one, else its [planning] acceleration (the documented estimate of what the axis reaches, and
    the wrist_capped variant's cap). ``seen`` {axis: fitted cap} of the same axis group: the
    estimate is scaled by how the seen caps compare with their own estimates (the geometric mean
    of the ratios: one scale per axis group, as the torque share is one per group)."""

    def estimate(i):
        if base.acceleration_cap_deg_s2 is not None and np.isfinite(base.acceleration_cap_deg_s2[i]):
            return float(base.acceleration_cap_deg_s2[i])
        plan = float(np.asarray(desc.planning_acceleration_deg_s2, float)[i])
        return plan if np.isfinite(plan) and plan > 0 else None

    own = estimate(axis)
    ratios = [np.log(v / estimate(i)) for i, v in (seen or {}).items() if estimate(i) is not None]
    if own is None or not ratios:
        return own
    return float(own * np.exp(np.mean(ratios)))


def robust_cost(r) -> float:
    """The least-squares objective of the fit (:data:`LOSS` soft-L1 at :data:`LOSS_SCALE_DEG`),
    as ``least_squares`` reports it times 2."""
    z = (np.asarray(r, float) / LOSS_SCALE_DEG) ** 2
    return float(LOSS_SCALE_DEG ** 2 * np.sum(2.0 * (np.sqrt(1.0 + z) - 1.0)))


def _share_bound(prob, x) -> tuple[float | None, str]:
    """What the recording says of a torque share whose Jacobian column vanishes (sigma inf): the
    least share that fits as well as the fitted one (bisection on the cost), when a smaller one
    fits worse (a main axis would lead a recorded run too slowly); every larger one fits alike.
    (that bound or None, the note)."""

    def cost(k):  # the fit's own (robust) objective: a plain sum of squares is not flat above the
        y = x.copy()  # bound where a run's duration residual dominates it
        y[0] = k
        with np.errstate(all="ignore"):
            return robust_cost(prob.residuals(y))

    base, floor = cost(x[0]), 0.05
    same = base * (1 + 1e-4) + 1e-9
    if cost(floor) <= same:
        return None, "not seen: no recorded run is limited by A1-A3 at any share"
    lo, hi = floor, float(x[0])
    for _ in range(12):  # 0.95 / 2^12: below 0.001
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if cost(mid) > same else (lo, mid)
    return hi, (f"at least {hi:.3f}: below it a main axis leads a recorded run too slowly; every larger "
                "share fits alike (no recorded run is limited by A1-A3)")


def run_misfit(par, case, shift) -> tuple[float, float]:
    """(position RMS [deg], duration error [s]) of the model ``par`` on one fitted case."""
    m = ControllerMotion(par).run(case.dyn, case.start, list(case.run.segments), tool=case.run.tool,
                                  step=case.rec.dt)
    sl = slice(case.win.first, case.win.last + 1)
    tm = case.rec.t[sl] - case.rec.t[case.win.depart] + shift
    q = np.column_stack([np.interp(tm, m.t, m.q[:, j], left=m.q[0, j], right=m.q[-1, j]) for j in range(6)])
    rms = float(np.sqrt(np.mean((case.rec.q_deg[sl] - q) ** 2)))
    return rms, m.duration_s - shift - case.measured_s
