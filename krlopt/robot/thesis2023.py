"""The 2023 thesis' MATLAB dynamics, errors included. FOR VALIDATION ONLY.

This reproduces the thesis' published energies (domain.md section 6) so its tables can be
checked; it is physically wrong and must not be used to optimise real programs. It is a
vectorised transcription of the thesis' appendix D (Siciliano's RNEA in DH frames) with:

1. A2 passed without its +90 deg offset (only A3 gets -90 deg): theta2 = A2 - 90 deg;
2. base acceleration (0, 0, -9.81) instead of (0, 0, +9.81): gravity acts upward;
3. the moment of link 2 on link 1 dropped: mu_1 gets no R_2 mu_2 term;
4. theta1 = -A1 in the kinematics, but qd1 and qdd1 keep the controller's sign;

and, as in the appendix, the moment term of a child's force written R (f_{i+1} x r_{i,Ci})
instead of (R f_{i+1}) x r_{i,Ci}. Inertial constants are placed with the thesis' own
dhtrafo(0, ..., 0), the CAD pose A = (0, -90, 90, 0, 0, 0). Weight compensation (on by
default, as in the thesis) subtracts the thesis' own gravity moment of links 2 and 3 (with
its upward gravity and its wrong arm pose) from link 2's moment. Torques are returned as the
thesis computes them, so that P_i = tau_i * qd_i (controller qd) is the thesis' P_mech.
"""

from __future__ import annotations

import numpy as np

from ..errors import RobotError
from .description import InertialSet, RobotDescription

THESIS_BASE_ACCELERATION = -9.81  # error 2: (0, 0, -9.81)
_Z = np.array([0.0, 0.0, 1.0])


def _dh_rot(theta, alpha):
    """Rotation (3, 3, M) of Rz(theta) Rx(alpha) for theta (M,) and a constant alpha."""
    c, s = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    zero = np.zeros_like(c)
    return np.array(
        [[c, -s * ca, s * sa], [s, c * ca, -c * sa], [zero, zero + sa, zero + ca]]
    )


def _mv(r, v):
    return np.einsum("abm,bm->am", r, v)


def _mtv(r, v):
    return np.einsum("bam,bm->am", r, v)


def _cross(a, b):
    a = np.broadcast_to(a, np.broadcast_shapes(a.shape, b.shape))
    b = np.broadcast_to(b, a.shape)
    return np.stack((a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]))


def _child_moment(rot, f, rec, right: bool):
    """The child-force term: (R f) x r (right) or the thesis' R (f x r)."""
    return _cross(_mv(rot, f), rec) if right else _mv(rot, _cross(f, rec))


def thesis_sign(desc: RobotDescription, a6_fixed: bool = False) -> np.ndarray:
    """Axis signs (6,) of the thesis' mapping: the description's, except that the thesis turns
    theta6 with +A6 (theta6 = A6 + 90 deg) where the published URDF turns it with -A6."""
    sign = np.array(desc.sign, dtype=float)
    if not a6_fixed:
        sign[5] = 1.0
    return sign


def thesis_angles(desc: RobotDescription, q, a2_offset: bool = False, a6_fixed: bool = False):
    """The thesis' full DH angles theta (6, M) [rad] from controller axes q (6, M) [rad].

    The thesis calls dhtrafo(A1, A2, A3 - 90 deg, ...), i.e. the right angles except theta2,
    which lacks its +90 deg (error 1) unless ``a2_offset``, and theta6, which turns with +A6.
    """
    sign = thesis_sign(desc, a6_fixed)[:, None]
    off = np.radians(desc.offset_deg + desc.theta_offset_deg)[:, None]
    theta = sign * q + off
    if not a2_offset:
        theta = theta - np.radians([0.0, 90.0, 0.0, 0.0, 0.0, 0.0])[:, None]
    return theta


def thesis_kernel(
    desc: RobotDescription, inertia: InertialSet, compensation: bool = True, fixed: frozenset = frozenset()
):
    """Kernel (q, qd, qdd) -> tau, arrays (6, M), controller rad in, the thesis' Nm out.

    ``fixed`` switches single errors off (for tests): any of ``{1, 2, 3, 4, "cross", "a6"}``; with
    all of them fixed the kernel is the right rigid-body model.
    """
    if inertia.frame != "base-at-pose":
        raise RobotError("thesis2023 needs an inertial set given in the base frame at a pose")
    alpha = np.radians(desc.alpha_deg)
    a_m, d_m = desc.a_m, desc.d_m
    # constants at the thesis' parameter pose dhtrafo(0, ..., 0): theta = theta_offset
    theta0 = np.radians(desc.controller_to_dh(inertia.pose_deg) + desc.theta_offset_deg)
    t0 = np.eye(4)
    rae, rec, inert = [], [], []
    for i in range(6):
        r = _dh_rot(np.array([theta0[i]]), alpha[i])[:, :, 0]
        t = np.eye(4)
        t[:3, :3] = r
        t[:3, 3] = [a_m[i] * np.cos(theta0[i]), a_m[i] * np.sin(theta0[i]), d_m[i]]
        t0 = t0 @ t
        rae.append(r.T @ t[:3, 3])
        rec.append(np.linalg.solve(t0, np.append(inertia.com_mm[i] / 1000.0, 1.0))[:3])
        xx, xy, xz, yy, yz, zz = inertia.inertia_kgm2[i]
        ib = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        inert.append(t0[:3, :3].T @ ib @ t0[:3, :3])
    mass = inertia.mass_kg
    rae = [x[:, None] for x in rae]
    rec = [x[:, None] for x in rec]
    z = _Z[:, None]
    sign1 = thesis_sign(desc, "a6" in fixed)[:, None]

    def kernel(q, qd, qdd):
        theta = thesis_angles(desc, q, a2_offset=1 in fixed, a6_fixed="a6" in fixed)
        if 4 in fixed:
            qd = qd * sign1
            qdd = qdd * sign1
        rot = [_dh_rot(theta[i], alpha[i]) for i in range(6)]
        zero = np.zeros((3, q.shape[1]), dtype=q.dtype)
        w, wd = zero, zero
        base_acc = -THESIS_BASE_ACCELERATION if 2 in fixed else THESIS_BASE_ACCELERATION
        a_prev = zero + np.array([0.0, 0.0, base_acc])[:, None]
        g = zero + np.array([0.0, 0.0, 9.81 if 2 in fixed else -9.81])[:, None]
        ws, wds, acom, fgrav = [], [], [], []
        for i in range(6):
            r = rot[i]
            w_new = _mtv(r, w + qd[i] * z)
            wd = _mtv(r, wd + qdd[i] * z + _cross(qd[i] * w, z))
            w = w_new
            a_prev = _mtv(r, a_prev) + _cross(wd, rae[i]) + _cross(w, _cross(w, rae[i]))
            acom.append(a_prev + _cross(wd, rec[i]) + _cross(w, _cross(w, rec[i])))
            g = _mtv(r, g)
            fgrav.append(mass[i] * g)
            ws.append(w)
            wds.append(wd)
        mugrav2 = 0.0
        if compensation:
            f3 = fgrav[2]
            mu3 = _cross(-f3, rae[2] + rec[2])
            f2 = _mv(rot[2], f3) + fgrav[1]
            child = _child_moment(rot[2], f3, rec[1], "cross" in fixed)
            mugrav2 = _cross(-f2, rae[1] + rec[1]) + _mv(rot[2], mu3) + child
        tau = np.empty_like(q)
        f = mu = None
        for i in range(5, -1, -1):
            own = mass[i] * acom[i]
            euler = inert[i] @ wds[i] + _cross(ws[i], inert[i] @ ws[i])
            if f is None:
                f_i = own
                mu_i = _cross(-f_i, rae[i] + rec[i]) + euler
            else:
                f_i = _mv(rot[i + 1], f) + own
                child = _child_moment(rot[i + 1], f, rec[i], "cross" in fixed)
                mu_i = _cross(-f_i, rae[i] + rec[i]) + child + euler
                if i != 0 or 3 in fixed:  # error 3: no R_2 mu_2 in mu_1
                    mu_i = mu_i + _mv(rot[i + 1], mu)
                if i == 1:
                    mu_i = mu_i - mugrav2
            tau[i] = _mv(rot[i], mu_i)[2]
            f, mu = f_i, mu_i
        if 4 in fixed:
            tau = tau * sign1
        return tau

    return kernel
