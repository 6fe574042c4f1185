"""Forward and closed-form inverse kinematics, KUKA Status and Turn.

Everything numeric comes from the robot description: the standard DH table
(``T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``, theta_i = sign_i * A_i + offset_i +
theta_offset_i), the flange frame relative to DH frame 6 (``[kinematics] flange_abc_deg``,
KUKA A, B, C; absent: the DH frame 6 itself), the axis ranges and ``a3_stretched_deg``.

Poses are KUKA frames (mm, deg, ``Rz(A)·Ry(B)·Rx(C)``) of the flange (KUKA's ``$FLANGE``, z out
of the flange: A 0, B 90, C 0 at A = (0, -90, 90, 0, 0, 0)), or of the TCP with a ``tool``
(flange -> TCP, a ``TOOL_DATA`` frame), in ROBROOT, or in a ``base`` (ROBROOT -> BASE):
``pose = base^-1 · flange · tool``. The chain itself is in :mod:`.chain`.

The inverse is the closed form of an ortho-parallel arm with a spherical wrist (the "OPW"
structure of Brandstötter, Angerer and Hofbaur 2014), written directly in the DH frames of the
description, so its signs follow from the same table as the forward kinematics: A1 from the
wrist centre (front / overhead), A2 and A3 from the planar two-link problem (two elbows),
A4..A6 from the wrist rotation (two flips): up to 8 solutions, plus A_i ± 360 where the axis
ranges allow it.

A URDF robot without a DH table (a side file with ``[urdf]`` and no ``[kinematics]``) gets its
forward kinematics from the URDF chain (:mod:`.urdf`, vectorised: one 4x4 product per joint
over all samples) and no inverse: Cartesian points raise :class:`RobotError`, axis points work;
its Status is None (Turn comes from the axis signs). With a DH table the DH chain serves
everything kinematic (it was checked against the URDF's flange when the description loaded).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from ..errors import AxisRangeError, RobotError, UnreachableError
from .chain import dh_chain, dh_flange_matrices, flange_in_dh6
from .chain import format_axes as _fmt_axes
from .description import RobotDescription
from .frames import as_matrix, invert, matrices_to_frames, rot_x, rot_z, wrap180

_RANGE_TOL = 1e-9  # deg, as RobotDescription.check_axes
_SINGULAR = 1e-9  # |sin| below which a joint angle is indeterminate (wrist / shoulder)
# |sin A5| below which the wrist is singular (A5 = 0, A4 from the hint): above it the solved A4
# and A6 carry rounding noise ~1e-15 / |sin A5| rad, up to ~1e-6 deg; forcing A5 = 0 below it
# moves a TCP 2 m from the flange by at most 2e-4 mm
_WRIST_SINGULAR = 1e-7
_NOISE_DEG = 1e-9  # a solved axis this close to 0 is 0 (rounding, not a sign: FK and IK agree on T)
# An axis this close to 0 has no sign the data can tell (a .dat gives angles to 1e-4 deg, and
# near A5 = 0 the solved A4, A6 carry noise of up to ~1e-5 deg): Turn may ask either sign of it.
TURN_ZERO_DEG = 1e-4
_STRETCHED_DEG = 1e-6  # |A3 - a3_stretched| below which both elbows are one (arccos noise)


@dataclass(frozen=True)
class Pose:
    """A Cartesian pose: X, Y, Z [mm], A, B, C [deg], Status ``s`` and Turn ``t`` (or None)."""

    x: float
    y: float
    z: float
    a: float
    b: float
    c: float
    s: int | None = None
    t: int | None = None

    def matrix(self) -> np.ndarray:
        """Homogeneous (4, 4) matrix, translation in mm."""
        return as_matrix(self)

    def as_dict(self) -> dict:
        return {k: getattr(self, k) for k in ("x", "y", "z", "a", "b", "c", "s", "t")}


# ---------------------------------------------------------------------------------------------
# the chain


NO_IK = ("this robot description has no closed-form inverse kinematics: use axis points (E6AXIS) "
         "or add a [kinematics] DH table")


def dh_theta(desc: RobotDescription, axes_deg) -> np.ndarray:
    """DH joint angles theta [rad] including theta_offset, shape of ``axes_deg`` (..., 6)."""
    return np.radians(desc.axes_to_dh_deg(axes_deg))


def axes_from_theta(desc: RobotDescription, theta_rad) -> np.ndarray:
    """Controller axes [deg] in (-180, 180] from DH angles theta [rad] (..., 6)."""
    return wrap180(desc.dh_deg_to_axes(np.degrees(theta_rad)))


_chain = dh_chain  # (..., 4, 4) ROBROOT -> DH frame ``upto`` (module .chain)
_flange_in_dh6 = flange_in_dh6


def flange_matrices(desc: RobotDescription, axes_deg) -> np.ndarray:
    """Flange frames in ROBROOT, (..., 4, 4) [mm] for axes (..., 6) [deg]; vectorised."""
    if not desc.has_dh:
        from .urdf import urdf_flange_matrices  # Pinocchio only for a URDF robot

        return urdf_flange_matrices(desc, axes_deg)
    return dh_flange_matrices(desc, axes_deg)


def forward_matrix(desc: RobotDescription, axes_deg, tool=None, base=None) -> np.ndarray:
    """``base^-1 · flange · tool`` as (..., 4, 4) [mm]; tool/base: frames or (4, 4) matrices."""
    out = flange_matrices(desc, axes_deg)
    if tool is not None:
        out = out @ as_matrix(tool)
    if base is not None:
        out = invert(base) @ out
    return out


def forward(desc: RobotDescription, axes_deg, tool=None, base=None) -> Pose:
    """Pose of the flange (or TCP with ``tool``, in BASE with ``base``) for six axes [deg]."""
    axes = np.asarray(axes_deg, dtype=float)
    if axes.shape != (6,):
        raise ValueError(f"forward needs six axis values, got shape {axes.shape}")
    frame = matrices_to_frames(forward_matrix(desc, axes, tool, base))
    s, t = status_turn(desc, axes)
    return Pose(*(float(v) for v in frame), s=s, t=t)


def flange_positions(desc: RobotDescription, axes_deg) -> np.ndarray:
    """Flange centres (N, 3) [mm] in ROBROOT for axes (N, 6) [deg]; no per-sample loop."""
    return flange_matrices(desc, axes_deg)[..., :3, 3]


def tcp_positions(desc: RobotDescription, axes_deg, tool=None) -> np.ndarray:
    """TCP positions (N, 3) [mm] in ROBROOT for axes (N, 6) [deg] and a tool frame."""
    return forward_matrix(desc, axes_deg, tool=tool)[..., :3, 3]


def wrist_centres(desc: RobotDescription, axes_deg) -> np.ndarray:
    """Wrist centres (..., 3) [mm] (origin of DH frame 4, where axes 4, 5, 6 meet)."""
    return _chain(desc, dh_theta(desc, axes_deg), upto=4)[..., :3, 3]


# ---------------------------------------------------------------------------------------------
# Status and Turn


def status_turn(desc: RobotDescription, axes_deg):
    """KUKA Status and Turn of axes (6,) -> (s, t) ints, or (N, 6) -> two (N,) int arrays.

    T bit i: A(i+1) < 0. S bit 0: wrist centre behind axis 1 (negative x in the frame turned
    with A1); bit 1: A3 >= ``a3_stretched_deg``; bit 2: A5 < 0. Without a DH table S is None.
    """
    axes = np.asarray(axes_deg, dtype=float)
    turn = ((axes < 0.0) * (1 << np.arange(6))).sum(axis=-1)
    if not desc.has_dh:
        return None, (int(turn) if axes.ndim == 1 else turn.astype(int))
    theta1 = dh_theta(desc, axes)[..., 0]
    wc = wrist_centres(desc, axes)
    ahead = wc[..., 0] * np.cos(theta1) + wc[..., 1] * np.sin(theta1)
    status = (ahead < 0.0) * 1 + (axes[..., 2] >= desc.a3_stretched_deg) * 2 + (axes[..., 4] < 0.0) * 4
    if axes.ndim == 1:
        return int(status), int(turn)
    return status.astype(int), turn.astype(int)


# ---------------------------------------------------------------------------------------------
# inverse


def _check_structure(desc: RobotDescription) -> None:
    if not desc.has_dh:
        raise RobotError(f"{desc.name}: {NO_IK}")
    alpha = np.asarray(desc.alpha_deg)
    right = np.isclose(np.abs(alpha[[0, 2, 3, 4]]), 90.0).all() and np.isclose(alpha[[1, 5]], 0.0).all()
    zero = np.isclose(desc.d_m[[1, 2, 4]], 0.0).all() and np.isclose(desc.a_m[3:], 0.0).all()
    if not (right and zero):
        raise RobotError(
            f"{desc.name}: closed-form inverse kinematics needs an ortho-parallel arm with a "
            "spherical wrist (alpha = ±90, 0, ±90, ±90, ±90, 0; d2 = d3 = d5 = 0; a4 = a5 = a6 = 0)"
        )




def _solve_dh6(desc: RobotDescription, t06: np.ndarray, hint_deg: np.ndarray) -> np.ndarray:
    """All geometric solutions (K, 6) [deg, in (-180, 180]] for the DH frame 6 pose ``t06``.

    ``hint_deg`` gives A1 and A4 where they are indeterminate (wrist centre on axis 1, A5 = 0).
    """
    _check_structure(desc)
    d_mm, a_mm, alpha = desc.d_m * 1000.0, desc.a_m * 1000.0, np.radians(desc.alpha_deg)
    hint = dh_theta(desc, hint_deg)
    wc = t06[:3, 3] - d_mm[5] * t06[:3, 2]
    s1, s3 = np.sin(alpha[0]), np.sin(alpha[2])
    s4, s5 = np.sin(alpha[3]), np.sin(alpha[4])
    rho = np.hypot(wc[0], wc[1])
    phi1 = np.arctan2(wc[1], wc[0]) if rho > _SINGULAR else hint[0]
    # second link of the planar problem: from joint 3 to the wrist centre, in frame 3
    link, psi = np.hypot(a_mm[2], d_mm[3]), np.arctan2(-s3 * d_mm[3], a_mm[2])
    y1 = (wc[2] - d_mm[0]) / s1
    solutions = []
    for theta1, reach in ((phi1, rho), (phi1 + np.pi, -rho)):
        x1 = reach - a_mm[0]
        cos_k = (x1 * x1 + y1 * y1 - a_mm[1] ** 2 - link**2) / (2.0 * a_mm[1] * link)
        if abs(cos_k) > 1.0 + 1e-12:
            continue
        kappa0 = np.arccos(np.clip(cos_k, -1.0, 1.0))
        for kappa in (kappa0, -kappa0) if kappa0 > 0.0 else (kappa0,):
            theta2 = np.arctan2(y1, x1) - np.arctan2(link * np.sin(kappa), a_mm[1] + link * np.cos(kappa))
            theta3 = kappa - psi
            arm = np.array([theta1, theta2, theta3, 0.0, 0.0, 0.0])
            r36 = _chain(desc, arm, upto=3)[:3, :3].T @ t06[:3, :3]
            v = r36[:, 2]
            cos5, sin_abs = -s4 * s5 * v[2], np.hypot(v[0], v[1])
            for sigma in (1.0, -1.0) if sin_abs > _WRIST_SINGULAR else (1.0,):
                if sin_abs > _WRIST_SINGULAR:
                    theta4 = np.arctan2(sigma * v[1], sigma * v[0])
                    theta5 = np.arctan2(s5 * sigma * sin_abs, cos5)
                else:  # axes 4 and 6 in line: keep A4 from the hint, A5 exactly 0 (or 180)
                    theta4, theta5 = hint[3], np.arccos(np.sign(cos5))
                m = rot_x(alpha[3]) @ rot_z(theta5) @ rot_x(alpha[4])
                n = m.T @ rot_z(theta4).T @ r36
                theta6 = np.arctan2(n[1, 0], n[0, 0])
                solutions.append([theta1, theta2, theta3, theta4, theta5, theta6])
    if not solutions:
        return np.zeros((0, 6))
    axes = axes_from_theta(desc, np.array(solutions))
    return np.where(np.abs(axes) < _NOISE_DEG, 0.0, axes)  # no -0.0 or -1e-14 with a Turn bit


def _target_dh6(desc: RobotDescription, pose_or_matrix, tool, base) -> np.ndarray:
    """DH frame 6 in ROBROOT for a pose: ``base · pose · tool^-1 · flange_in_dh6^-1``."""
    target = as_matrix(pose_or_matrix)
    if target.shape != (4, 4):
        raise ValueError(f"inverse kinematics needs one pose, got shape {target.shape}")
    flange = as_matrix(base) @ target @ invert(tool)
    return flange @ invert(_flange_in_dh6(desc))


def _describe(pose_or_matrix) -> str:
    if isinstance(pose_or_matrix, Pose):
        p = pose_or_matrix
        text = f"X {p.x:.3f}, Y {p.y:.3f}, Z {p.z:.3f}, A {p.a:.3f}, B {p.b:.3f}, C {p.c:.3f}"
    else:
        v = matrices_to_frames(as_matrix(pose_or_matrix))
        text = ", ".join(f"{k} {x:.3f}" for k, x in zip("XYZABC", v, strict=True))
    return "{" + text + "}"


def _variants(desc: RobotDescription, axes: np.ndarray) -> list[np.ndarray]:
    """Every A_i + k·360 (k = -1, 0, 1) combination of one solution that lies in the ranges."""
    lo, hi = desc.axis_min_deg - _RANGE_TOL, desc.axis_max_deg + _RANGE_TOL
    per_axis = [[v for v in (a - 360.0, a, a + 360.0) if lo[i] <= v <= hi[i]] for i, a in enumerate(axes)]
    return [np.array(combo) for combo in itertools.product(*per_axis)]


def _unique(rows: list[np.ndarray]) -> np.ndarray:
    out: list[np.ndarray] = []
    for row in rows:
        if not any(np.allclose(row, o, atol=1e-7) for o in out):
            out.append(row)
    return np.array(out).reshape(-1, 6)


def inverse_all(desc: RobotDescription, pose_or_matrix, tool=None, base=None, near=None) -> np.ndarray:
    """Every solution (K, 6) [deg] within the axis ranges, ± 360 variants included.

    Raises :class:`UnreachableError` when the pose is out of reach and
    :class:`AxisRangeError` when it is reachable only outside the axis ranges. ``near``
    (axes, deg) picks A1/A4 at the shoulder/wrist singularities (default 0).
    """
    hint = np.zeros(6) if near is None else np.asarray(near, dtype=float)
    base_solutions = _solve_dh6(desc, _target_dh6(desc, pose_or_matrix, tool, base), hint)
    if len(base_solutions) == 0:
        raise UnreachableError(f"pose {_describe(pose_or_matrix)} is out of reach of {desc.name}")
    rows = [v for sol in base_solutions for v in _variants(desc, sol)]
    if not rows:
        raise AxisRangeError(
            f"pose {_describe(pose_or_matrix)}: every solution is outside the axis ranges "
            f"(e.g. {_fmt_axes(base_solutions[0])})"
        )
    return _unique(rows)


def inverse(desc: RobotDescription, pose, tool=None, base=None, s=None, t=None, near=None) -> np.ndarray:
    """Axes (6,) [deg] for a pose: with Status and Turn the matching solution, else the one
    nearest ``near`` (axes, deg). S and T default to the pose's own (a :class:`Pose`).

    Turn is KUKA's: bit i set when A(i+1) < 0, so an axis at exactly 0 counts as positive. Where
    the pose puts an axis at 0 (within :data:`TURN_ZERO_DEG`) and Turn asks it negative, the only
    other value, -360, is used if the axis range holds it; else the axis stays at 0 and the answer's
    Turn lacks that bit (the pose is reached at 0 or not at all): :func:`turn_mismatch` names it.
    An axis within that tolerance below 0 where Turn asks it positive is 0.

    Raises :class:`UnreachableError` (out of reach, no solution with that S) and
    :class:`AxisRangeError` (the S/T solution lies outside the axis ranges).
    """
    if isinstance(pose, Pose):
        s = pose.s if s is None else s
        t = pose.t if t is None else t
    hint = np.zeros(6) if near is None else np.asarray(near, dtype=float)
    what = _describe(pose)
    if s is not None and t is not None:
        base_solutions = _solve_dh6(desc, _target_dh6(desc, pose, tool, base), hint)
        if len(base_solutions) == 0:
            raise UnreachableError(f"pose {what} is out of reach of {desc.name}")
        status, _ = status_turn(desc, base_solutions)
        # at A5 = 0 (wrist singular) either sign of A5 is the same pose: ignore S bit 2 there;
        # on the stretched arm both elbows are one: ignore S bit 1 there
        care = np.where(np.abs(base_solutions[:, 4]) < 1e-9, 3, 7)
        care &= np.where(np.abs(base_solutions[:, 2] - desc.a3_stretched_deg) < _STRETCHED_DEG, 5, 7)
        matching = base_solutions[((status ^ int(s)) & care) == 0]
        if len(matching) == 0:
            known = ", ".join(str(v) for v in sorted(set(status.tolist())))
            raise UnreachableError(f"pose {what}: no solution with S {s} (reachable with S {known})")
        axes = _apply_turn(desc, matching[0], int(t))
        if (axes[4] < 0.0) != bool(int(s) & 4) and abs(axes[4]) > TURN_ZERO_DEG:
            raise UnreachableError(f"pose {what}: S {s} and T {t} disagree on the sign of A5")
        desc.check_axes(axes, what=f"pose {what} with S {s}, T {t}: {_fmt_axes(axes)}")
        return axes
    candidates = inverse_all(desc, pose, tool, base, near=near)
    if s is not None:
        candidates = candidates[status_turn(desc, candidates)[0] == (int(s) & 7)]
    if t is not None:
        candidates = candidates[status_turn(desc, candidates)[1] == (int(t) & 63)]
    if len(candidates) == 0:
        raise UnreachableError(f"pose {what}: no solution within the axis ranges with S {s}, T {t}")
    if len(candidates) == 1:
        return candidates[0]
    if near is None:
        raise RobotError(f"pose {what}: {len(candidates)} solutions; give S and T or the axes to be near")
    return candidates[np.argmin(np.linalg.norm(candidates - hint, axis=1))]


def _apply_turn(desc: RobotDescription, axes: np.ndarray, turn: int) -> np.ndarray:
    """Shift each axis by ± 360 so that its sign matches Turn bit i (set: A < 0, clear: A >= 0).

    An axis within :data:`TURN_ZERO_DEG` of 0 is 0 when Turn asks it positive, and stays 0 when
    Turn asks it negative unless the range holds -360 (see :func:`inverse`)."""
    out = axes.copy()
    for i in range(6):
        negative = bool(turn >> i & 1)
        if negative == (out[i] < 0.0):
            continue
        if abs(out[i]) <= TURN_ZERO_DEG:
            if not negative:
                out[i] = 0.0
            elif desc.axis_min_deg[i] - _RANGE_TOL <= out[i] - 360.0:
                out[i] -= 360.0
            else:
                out[i] = 0.0
        elif negative:
            out[i] -= 360.0
        else:
            out[i] += 360.0
    return out


def turn_mismatch(desc: RobotDescription, axes, turn: int) -> list[int]:
    """Axes (1..6) whose sign in ``axes`` differs from Turn bit i: where :func:`inverse` met the
    pose with an axis at 0 that Turn asks negative (empty when the Turn was met)."""
    _, got = status_turn(desc, np.asarray(axes, dtype=float))
    return [i + 1 for i in range(6) if (int(got) ^ int(turn)) >> i & 1]
