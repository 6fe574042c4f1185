"""Limits as objects the solver and the safety check iterate (in the spirit of toppra's constraints).

A :class:`Limit` looks at one evaluated motion and returns normalised margins (>= 0 where the
limit holds, e.g. ``1 - |qd| / limit``) and, when broken, a sentence saying where. New limits
(clearance to a cell, software limit switches, a time budget) are one class each instead of one
more keyword through every layer: :func:`standard_limits` builds the robot's own, and callers
append theirs (``extra_limits`` of the optimiser and the safety re-check).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..motion.base import SampledMotion
from . import margin_kernels as _kernels


@dataclass
class MotionEvaluation:
    """One motion with its dynamics: what a limit is checked on."""

    motion: SampledMotion
    tau: np.ndarray  # (N, 6) gear-output torque [Nm]
    power: np.ndarray  # (N, 6) [W]
    tool: object = None  # TCP frame of the move (None: the flange)
    dyn: object = None  # the dynamics it was evaluated on (the grid energy needs its drives and friction)


class Limit(Protocol):
    name: str

    def margin(self, ev: MotionEvaluation) -> np.ndarray:
        """Normalised margins (any shape, >= 0 feasible)."""
        ...

    def breach(self, ev: MotionEvaluation) -> str | None:
        """Why ``ev`` breaks this limit (where, by how much), or None when it holds."""
        ...


# relative: an executed motion runs *at* its speed limit, up to the numerics of its profiles:
# ruckig's jerk-limited profiles, blended, reach 2.5e-7 of the limit beyond it (A4 of the thesis
# move at VEL 45 %: 2e-5 deg/s of 80.6 deg/s). A part per million (0.0002 deg/s at 179 deg/s)
# is far below what a controller resolves; below it the fine-grid check rejected every best
# candidate, on some BLAS kernels and not on others (#25 item 5)
ROUNDING = 1e-6
TIME_ROUNDING_S = 1e-6  # a duration within a microsecond of its budget keeps it (same reason)


def _worst(excess: np.ndarray, t: np.ndarray, what: str, unit: str) -> str | None:
    """The sentence for the largest positive ``excess`` (N, 6), or None when there is none."""
    if excess.size == 0 or not excess.max() > 0.0:
        return None
    k, i = np.unravel_index(int(np.argmax(excess)), excess.shape)
    return f"breaks the {what} of A{i + 1} by {excess[k, i]:.3g} {unit} at t = {t[k]:.3f} s"


@dataclass(frozen=True)
class SpeedLimit:
    """|qd| <= the axis speed limit x VEL % in force at each sample (the motion says which)."""

    name: str = "speed"

    def margin(self, ev):
        m = ev.motion
        return 1.0 + ROUNDING - np.abs(m.qd) / np.maximum(m.speed_limit_deg_s, 1e-12)

    def breach(self, ev):
        m = ev.motion
        return _worst(np.abs(m.qd) - m.speed_limit_deg_s * (1 + ROUNDING), m.t, "speed limit", "deg/s")


@dataclass(frozen=True)
class AccelerationLimit:
    """|qdd| <= limit (6,) [deg/s^2]."""

    limit_deg_s2: np.ndarray
    name: str = "acceleration"

    def margin(self, ev):
        return 1.0 + ROUNDING - np.abs(ev.motion.qdd) / self.limit_deg_s2

    def breach(self, ev):
        m = ev.motion
        excess = np.abs(m.qdd) - self.limit_deg_s2 * (1 + ROUNDING)
        return _worst(excess, m.t, "acceleration limit", "deg/s^2")


@dataclass(frozen=True)
class TorqueLimit:
    """|tau| <= limit (6,) [Nm] at the gear output."""

    limit_nm: np.ndarray
    name: str = "torque"

    def margin(self, ev):
        return 1.0 - np.abs(ev.tau) / self.limit_nm

    def breach(self, ev):
        return _worst(np.abs(ev.tau) - self.limit_nm, ev.motion.t, "torque limit", "Nm")


@dataclass(frozen=True)
class AxisRangeLimit:
    """Software limit switches: axis_min <= q <= axis_max [deg]."""

    lower_deg: np.ndarray
    upper_deg: np.ndarray
    name: str = "axis range"

    def margin(self, ev):
        q = ev.motion.q
        return np.minimum(q - self.lower_deg, self.upper_deg - q) / (self.upper_deg - self.lower_deg)

    def breach(self, ev):
        q = ev.motion.q
        return _worst(np.maximum(self.lower_deg - q, q - self.upper_deg), ev.motion.t, "axis range", "deg")


@dataclass(frozen=True)
class TimeBudget:
    """The move takes at most ``max_duration_s`` (the original's time + tolerance + slack), timed
    as :func:`krlopt.motion.timing.move_duration` says (to standstill, or until the next motion
    starts); ``max_next_start_s``, for an end that blends into a motion krlopt does not know:
    the next motion starts no later than that either (the conservative rule: both timings hold)."""

    max_duration_s: float
    name: str = "time budget"
    max_next_start_s: float | None = None

    def _bounds(self, ev):
        from ..motion.timing import move_duration, next_start_s

        yield move_duration(ev.motion), self.max_duration_s, ""
        nxt = next_start_s(ev.motion) if self.max_next_start_s is not None else None
        if nxt is not None:
            yield nxt, self.max_next_start_s, " until the next motion starts"

    def margin(self, ev):
        return np.array([self.worst(ev)])

    def worst(self, ev) -> float:
        """The smallest of :meth:`margin` (what :func:`worst_margins` takes)."""
        return min(1.0 - (d - TIME_ROUNDING_S) / top for d, top, _ in self._bounds(ev))

    def breach(self, ev):
        for d, top, what in self._bounds(ev):
            if d > top + TIME_ROUNDING_S:
                return f"takes {d:.3f} s{what}, {d - top:.3f} s beyond its time budget of {top:.3f} s"
        return None


class DeviationLimit:
    """TCP distance [mm] of every sample to the original path (its nearest sample) <= ``max_mm``.

    The executed motions of the two programs need not share a time grid, so the distance is to
    the original path as a curve, not at the same time.
    """

    name = "TCP deviation"

    def __init__(self, desc, reference_q_deg, max_mm: float, tool=None):
        from scipy.spatial import cKDTree

        from ..robot.kinematics import tcp_positions

        self._fk, self.desc, self.tool, self.max_mm = tcp_positions, desc, tool, float(max_mm)
        self.reference = np.asarray(tcp_positions(desc, np.asarray(reference_q_deg, float), tool=tool), float)
        # nearest reference sample of every sample in O(N log M) (the all-pairs distances took
        # most of a move's time with --max-deviation); the distances are the same
        self._tree = cKDTree(self.reference)

    def distances(self, ev) -> np.ndarray:
        return self.distances_of(ev.motion.q)

    def distances_of(self, q_deg) -> np.ndarray:
        """Each sample's distance [mm] to the reference path (its nearest sample)."""
        p = np.asarray(self._fk(self.desc, np.asarray(q_deg, float), tool=self.tool), dtype=float)
        return self._tree.query(p, k=1)[0]

    def margin(self, ev):
        return 1.0 - self.distances(ev) / self.max_mm

    def breach(self, ev):
        d = float(self.distances(ev).max())
        if d <= self.max_mm:
            return None
        return f"TCP deviation {d:.1f} mm beyond --max-deviation {self.max_mm:g} mm"


def path_deviation_mm(desc, q_deg, reference_q_deg, tool=None) -> float:
    """Largest TCP distance [mm] of the path ``q_deg`` to the path ``reference_q_deg`` (as a curve)."""
    return float(DeviationLimit(desc, reference_q_deg, 1.0, tool).distances_of(q_deg).max())


def standard_limits(desc, speed: bool = True, acceleration: bool = True, torque: bool = True) -> list:
    """The robot's own limits: axis range, speed x VEL %, acceleration (when it has them), torque."""
    out: list = [AxisRangeLimit(np.asarray(desc.axis_min_deg, float), np.asarray(desc.axis_max_deg, float))]
    if speed:
        out.append(SpeedLimit())
    if acceleration and desc.acceleration_deg_s2 is not None:
        out.append(AccelerationLimit(np.asarray(desc.acceleration_deg_s2, dtype=float)))
    if torque:
        out.append(TorqueLimit(np.asarray(desc.torque_nm, dtype=float)))
    return out


def first_breach(ev: MotionEvaluation, limits) -> str | None:
    """The first limit ``ev`` breaks, as a sentence naming the limit, or None."""
    if not all(np.all(np.isfinite(a)) for a in (ev.motion.q, ev.motion.qd, ev.motion.qdd, ev.tau)):
        return "the motion has non-finite values"
    for limit in limits:
        why = limit.breach(ev)
        if why:
            return why if why.startswith("TCP") else f"the motion {why}"
    return None


_NONE = np.zeros(6)
_LIMIT_ARRAYS = ("lower_deg", "upper_deg", "limit_deg_s2", "limit_nm")


def _evaluation_shape(ev: MotionEvaluation):
    """(N, axes) when every array the compiled pass reads is a float array of that shape, else None."""
    m = ev.motion
    shape = getattr(m.q, "shape", ())
    if len(shape) != 2 or not all(isinstance(a, np.ndarray) and a.dtype == np.float64 and a.shape == shape
                                  for a in (m.q, m.qd, m.qdd, ev.tau, m.speed_limit_deg_s)):
        return None
    return shape


def _fits(limit, n_axes: int) -> bool:
    """Whether ``limit``'s own arrays are float (axes,) ones (anything else: its numpy margin)."""
    return all(isinstance(a, np.ndarray) and a.dtype == np.float64 and a.shape == (n_axes,)
               for a in (getattr(limit, f, None) for f in _LIMIT_ARRAYS)
               if a is not None)


_SLOTS = {AxisRangeLimit: _kernels.AXIS_RANGE, SpeedLimit: _kernels.SPEED,
          AccelerationLimit: _kernels.ACCELERATION, TorqueLimit: _kernels.TORQUE}


_PLANS: dict = {}  # (ids of a limits list, axes) -> its plan (the limits kept alive: their ids stay unique)


def _plan(limits, n_axes: int):
    """Which limits the compiled pass takes: (the limits, flags (4,), {index: slot}, the
    kernel's limit arrays, the indices of the others); built once per list of limits."""
    key = (tuple(map(id, limits)), n_axes)
    plan = _PLANS.get(key)
    if plan is not None:
        return plan
    flags = np.zeros(4, dtype=np.int8)
    where, others = {}, []
    arrays = dict.fromkeys(("lower", "upper", "acc", "torque"), _NONE)
    for j, limit in enumerate(limits):
        slot = _SLOTS.get(type(limit)) if n_axes else None
        if slot is None or flags[slot] or not _fits(limit, n_axes):
            others.append(j)
            continue
        flags[slot], where[j] = 1, slot
        if slot == _kernels.AXIS_RANGE:
            arrays["lower"], arrays["upper"] = limit.lower_deg, limit.upper_deg
        elif slot == _kernels.ACCELERATION:
            arrays["acc"] = limit.limit_deg_s2
        elif slot == _kernels.TORQUE:
            arrays["torque"] = limit.limit_nm
    if len(_PLANS) >= 64:
        _PLANS.pop(next(iter(_PLANS)))
    plan = _PLANS[key] = (tuple(limits), flags, where, arrays, others)
    return plan


def worst_margins(ev: MotionEvaluation, limits) -> np.ndarray:
    """The smallest margin of each limit (L,): what a derivative-free solver keeps >= 0.

    The robot's own limits (one of each kind) in one compiled pass
    (:func:`.margin_kernels.standard_minima`, the same floats as ``np.min`` of their
    ``margin``), a limit with ``worst`` through it, any other as ``np.min`` of its margins."""
    limits = limits if isinstance(limits, list | tuple) else list(limits)
    shape = _evaluation_shape(ev)
    kept, flags, where, arrays, others = _plan(limits, 0 if shape is None else shape[1])
    out = np.empty(len(kept))
    for j in others:
        limit = kept[j]
        worst = getattr(limit, "worst", None)
        out[j] = worst(ev) if worst is not None else float(np.min(limit.margin(ev)))
    if where:
        m = ev.motion
        minima = _kernels.standard_minima(m.q, m.qd, m.qdd, ev.tau, m.speed_limit_deg_s, arrays["lower"],
                                          arrays["upper"], arrays["acc"], arrays["torque"], 1.0 + ROUNDING,
                                          flags)
        for j, slot in where.items():
            out[j] = minima[slot]
    return out
