"""Inverse dynamics of the arm, vectorised over samples: torques, gravity, derivatives, energy.

Everything here is in CONTROLLER axes A1..A6 (rad, rad/s, rad/s^2 in; Nm out), with the sign
chosen so that P_i = tau_i * qd_i is the mechanical power of axis i: angles go to the model as
theta = sign * A + offset and torques come back multiplied by ``sign``.

Implementation (measured with ``benchmarks/bench_dynamics.py``, 301 samples, 2-core box):
- ``torques``: a numpy recursive Newton-Euler over the 6 links, arrays (3, N), no per-sample
  loop; about 10x faster than a per-sample ``pin.rnea`` loop (``torques_reference``, kept as
  the baseline and as the second implementation the tests compare with to 1e-9).
- ``derivatives`` / ``jvp``: complex-step differentiation of that same numpy RNEA (every
  operation is analytic, so the result is exact to rounding, no step-size trade-off); all
  directions go through one batched call. ``derivatives_reference`` is the per-sample
  ``pin.computeRNEADerivatives`` loop the tests check against.
- Weight compensation (description ``[compensation]``): the static gravity torque that the
  listed links (2 and 3) cause at the listed axis (2) is subtracted from that axis' torque,
  computed in the same recursion (not the wrist links, not the payload).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import RobotError
from ..krl.model import Load
from .description import RobotDescription, load_robot
from .payload import load_inertia
from .pinocchio_model import build_model

GRAVITY = 9.81  # m/s^2, acting along -z of the base
MODELS = ("rigid", "thesis2023")
_H = 1e-30  # complex step


def _cross(a, b):
    """Cross product of (3, ...) arrays (either may be a constant (3,) vector)."""
    return np.stack(
        (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
    )


@dataclass(frozen=True)
class RigidKernel:
    """Numpy RNEA of a Pinocchio chain of revolute-Z joints (model angles theta, rad).

    Per joint j: placement rotation ``rot[j]`` (3,3) and translation ``pos[j]`` (3,) in the
    parent joint frame; mass ``mass[j]``, centre of mass ``com[j]`` and inertia about it
    ``inertia[j]`` in joint frame j. ``comp`` = (axis index, link indices) or None.
    """

    rot: np.ndarray  # (6, 3, 3)
    pos: np.ndarray  # (6, 3)
    mass: np.ndarray  # (6,)
    com: np.ndarray  # (6, 3)
    inertia: np.ndarray  # (6, 3, 3)
    comp: tuple[int, tuple[int, ...]] | None = None

    @classmethod
    def from_model(cls, model: pin.Model, comp=None) -> RigidKernel:
        rot = np.array([model.jointPlacements[j].rotation for j in range(1, 7)])
        pos = np.array([model.jointPlacements[j].translation for j in range(1, 7)])
        ins = [model.inertias[j] for j in range(1, 7)]
        return cls(
            rot, pos, np.array([i.mass for i in ins]), np.array([i.lever for i in ins]),
            np.array([i.inertia for i in ins]), comp,
        )

    def __call__(self, th, thd, thdd, gravity: bool = True):
        """Model joint torques (6, M) for theta, theta-dot, theta-ddot (6, M) (real or complex)."""
        c, s = np.cos(th), np.sin(th)
        shape = th.shape[1:]
        zero = np.zeros((3,) + shape, dtype=th.dtype)
        w, wd = zero, zero
        a = zero.copy()
        a[2] = GRAVITY if gravity else 0.0
        g = np.zeros((3,) + shape, dtype=th.dtype)
        g[2] = GRAVITY
        rots, ups, forces, moments = [], [], [], []
        for j in range(6):
            p = self.pos[j]
            if j:
                a = a + _cross(wd, p) + _cross(w, _cross(w, p))
            cj, sj = c[j], s[j]
            rot_t = self.rot[j].T

            def rt(v, cj=cj, sj=sj, rot_t=rot_t):
                u = np.tensordot(rot_t, v, 1)
                return np.stack((cj * u[0] + sj * u[1], cj * u[1] - sj * u[0], u[2]))

            wp, wdp, a = rt(w), rt(wd), rt(a)
            w = wp + np.stack((zero[0], zero[0], thd[j]))
            wd = wdp + np.stack((wp[1] * thd[j], -wp[0] * thd[j], thdd[j]))
            cm = self.com[j]
            acc = a + _cross(wd, cm) + _cross(w, _cross(w, cm))
            inert = self.inertia[j]
            forces.append(self.mass[j] * acc)
            moments.append(np.tensordot(inert, wd, 1) + _cross(w, np.tensordot(inert, w, 1)))
            rots.append((cj, sj))
            if self.comp is not None:
                g = rt(g)
                ups.append(g)
        tau = np.empty_like(th)
        f = n = None
        for j in range(5, -1, -1):
            fj = forces[j]
            nj = moments[j] + _cross(self.com[j], fj)
            if f is not None:
                fc, nc = self._to_parent(f, rots[j + 1], j + 1), self._to_parent(n, rots[j + 1], j + 1)
                fj = fj + fc
                nj = nj + nc + _cross(self.pos[j + 1], fc)
            f, n = fj, nj
            tau[j] = n[2]
        if self.comp is not None:
            tau[self.comp[0]] = tau[self.comp[0]] - self._static(ups, rots)
        return tau

    def _to_parent(self, v, cs, j):
        """Rotate (3, M) from joint frame j into joint frame j-1: rot[j] @ Rz(theta_j) @ v."""
        cj, sj = cs
        u = np.stack((cj * v[0] - sj * v[1], sj * v[0] + cj * v[1], v[2]))
        return np.tensordot(self.rot[j], u, 1)

    def _static(self, ups, rots):
        """Static gravity torque that the compensated links cause at the compensated axis."""
        axis, links = self.comp
        f = n = None
        for j in range(max(links), axis - 1, -1):
            fj = self.mass[j] * ups[j] if j in links else 0.0 * ups[j]
            nj = _cross(self.com[j], fj)
            if f is not None:
                fc, nc = self._to_parent(f, rots[j + 1], j + 1), self._to_parent(n, rots[j + 1], j + 1)
                fj = fj + fc
                nj = nj + nc + _cross(self.pos[j + 1], fc)
            f, n = fj, nj
        return n[2]


@dataclass(eq=False)
class Dynamics:
    """Inverse dynamics of one (robot, inertial set, payload, compensation, variant).

    ``model`` is the Pinocchio model (rigid, right physics) the reference methods use;
    ``kernel(q, qd, qdd)`` maps controller arrays (6, M) to controller torques (6, M).
    """

    desc: RobotDescription
    model: pin.Model
    variant: str
    compensation: bool
    kernel: object = field(repr=False)
    comp_model: pin.Model | None = field(default=None, repr=False)

    @staticmethod
    def _stack(*arrays):
        arrs = [np.asarray(x, dtype=float) for x in arrays]
        n = np.broadcast_shapes(*(x.shape for x in arrs))
        if len(n) != 2 or n[1] != 6:
            raise ValueError(f"joint arrays must have shape (N, 6), got {n}")
        return [np.broadcast_to(x, n) for x in arrs]

    def torques(self, q, qd, qdd) -> np.ndarray:
        """Axis torques (N, 6) [Nm] for q (N, 6) [rad], qd [rad/s], qdd [rad/s^2]."""
        q, qd, qdd = self._stack(q, qd, qdd)
        return self.kernel(q.T, qd.T, qdd.T).T

    def gravity(self, q) -> np.ndarray:
        """Static torques (N, 6) [Nm] holding the arm at q (N, 6) [rad] (with compensation)."""
        q = np.asarray(q, dtype=float)
        z = np.zeros_like(q)
        return self.torques(q, z, z)

    def jvp(self, q, qd, qdd, dq, dqd, dqdd) -> np.ndarray:
        """Directional derivatives (K, N, 6) of the torques along K directions (K, N, 6) each."""
        q, qd, qdd = self._stack(q, qd, qdd)
        dq, dqd, dqdd = (np.asarray(x, dtype=float) for x in (dq, dqd, dqdd))
        k = np.broadcast_shapes(dq.shape, dqd.shape, dqdd.shape)[0]
        n = q.shape[0]

        def pert(x, dx):
            z = np.broadcast_to(x, (k, n, 6)) + 1j * _H * np.broadcast_to(dx, (k, n, 6))
            return z.reshape(k * n, 6).T

        tau = self.kernel(pert(q, dq), pert(qd, dqd), pert(qdd, dqdd))
        return (tau.imag / _H).T.reshape(k, n, 6)

    def derivatives(self, q, qd, qdd) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """dtau/dq, dtau/dqd, dtau/dqdd, each (N, 6, 6) with [k, i, j] = d tau_i / d x_j."""
        q, qd, qdd = self._stack(q, qd, qdd)
        n = q.shape[0]
        eye = np.eye(6)[:, None, :]  # (6, 1, 6)
        zero = np.zeros((6, 1, 6))
        dirs_q = np.concatenate((eye, zero, zero))
        dirs_qd = np.concatenate((zero, eye, zero))
        dirs_qdd = np.concatenate((zero, zero, eye))
        d = self.jvp(q, qd, qdd, dirs_q, dirs_qd, dirs_qdd)  # (18, N, 6)
        d = d.reshape(3, 6, n, 6).transpose(0, 2, 3, 1)  # (3, N, i, j)
        return d[0], d[1], d[2]

    def potential_energy(self, q) -> np.ndarray:
        """Potential energy (N,) [J] of links and payload at q (N, 6) (rigid model, no cylinder)."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        th = np.radians(self.desc.offset_deg) + self.desc.sign * q
        data = self.model.createData()
        out = np.empty(len(q))
        for k, x in enumerate(th):  # not a hot path: tests and diagnostics only
            out[k] = pin.computePotentialEnergy(self.model, data, x)
        return out

    def _to_model(self, q, qd, qdd):
        sign = self.desc.sign
        return np.radians(self.desc.offset_deg) + sign * q, sign * qd, sign * qdd

    def torques_reference(self, q, qd, qdd) -> np.ndarray:
        """Per-sample ``pin.rnea`` loop (N, 6) [Nm]: the baseline and second implementation."""
        if self.variant != "rigid":
            raise RobotError("torques_reference exists for the rigid model only")
        q, qd, qdd = self._stack(q, qd, qdd)
        th, thd, thdd = self._to_model(q, qd, qdd)
        data = self.model.createData()
        out = np.array([pin.rnea(self.model, data, a, b, c) for a, b, c in zip(th, thd, thdd, strict=True)])
        if self.comp_model is not None:
            cdata = self.comp_model.createData()
            axis = self.desc.compensation_axis - 1
            out[:, axis] -= [pin.computeGeneralizedGravity(self.comp_model, cdata, a)[axis] for a in th]
        return out * self.desc.sign

    def derivatives_reference(self, q, qd, qdd) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per-sample ``pin.computeRNEADerivatives`` loop; same layout as :meth:`derivatives`."""
        if self.variant != "rigid":
            raise RobotError("derivatives_reference exists for the rigid model only")
        q, qd, qdd = self._stack(q, qd, qdd)
        th, thd, thdd = self._to_model(q, qd, qdd)
        data = self.model.createData()
        n = len(q)
        dq, dv, da = np.empty((n, 6, 6)), np.empty((n, 6, 6)), np.empty((n, 6, 6))
        for k in range(n):
            pin.computeRNEADerivatives(self.model, data, th[k], thd[k], thdd[k])
            dq[k], dv[k], da[k] = data.dtau_dq, data.dtau_dv, data.M
        da = np.triu(da) + np.triu(da, 1).transpose(0, 2, 1)
        if self.comp_model is not None:
            cdata = self.comp_model.createData()
            axis = self.desc.compensation_axis - 1
            for k in range(n):
                dq[k, axis] -= pin.computeGeneralizedGravityDerivatives(self.comp_model, cdata, th[k])[axis]
        s = self.desc.sign
        scale = s[:, None] * s[None, :]  # d(s_i tau_i)/d(A_j) = s_i dtau_i/dtheta_j s_j
        return dq * scale, dv * scale, da * scale


def _rigid_kernel(desc: RobotDescription, model: pin.Model, compensation: bool):
    comp = None
    if compensation and desc.compensation_axis is not None:
        comp = (int(desc.compensation_axis) - 1, tuple(int(i) - 1 for i in desc.compensation_links))
    inner = RigidKernel.from_model(model, comp)
    sign = desc.sign[:, None]
    off = np.radians(desc.offset_deg)[:, None]

    def kernel(q, qd, qdd):
        return sign * inner(off + sign * q, sign * qd, sign * qdd)

    kernel.inner = inner
    return kernel


def _compensation_model(desc: RobotDescription, model: pin.Model) -> pin.Model | None:
    """A copy of ``model`` in which only the compensated links have mass (no payload)."""
    if desc.compensation_axis is None:
        return None
    comp = build_model(desc, _inertia_of(model, desc))
    for j in range(1, 7):
        if j not in desc.compensation_links:
            comp.inertias[j] = pin.Inertia.Zero()
    return comp


def _inertia_of(model, desc):
    return model._krlopt_inertia  # set in build_dynamics


_CACHE: dict[tuple, Dynamics] = {}


def _payload_key(payload: Load | None):
    if payload is None:
        return None
    cm = payload.cm
    return (float(payload.mass_kg), cm.x, cm.y, cm.z, cm.a, cm.b, cm.c, tuple(map(float, payload.inertia)))


def build_dynamics(
    robot: str | Path | RobotDescription | None = None,
    inertia: str | None = None,
    payload: Load | None = None,
    compensation: bool = True,
    model: str = "rigid",
) -> Dynamics:
    """The (cached) :class:`Dynamics` of a robot; ``model`` is ``rigid`` or ``thesis2023``.

    ``inertia`` names an inertial set of the description (default: its default set);
    ``payload`` is a KRL load on the flange (``M -1``: the rated payload, with a warning).
    """
    if model not in MODELS:
        raise RobotError(f"unknown dynamics model {model!r} (known: {', '.join(MODELS)})")
    desc = robot if isinstance(robot, RobotDescription) else load_robot(robot)
    inert = desc.inertia(inertia)
    key = (str(desc.path), desc.name, inert.name, _payload_key(payload), bool(compensation), model)
    if key in _CACHE:
        return _CACHE[key]
    pin_model = build_model(desc, inert, load_inertia(payload, desc) if payload is not None else None)
    comp_model = None
    if compensation and desc.compensation_axis is not None:
        comp_model = build_model(desc, inert)
        for j in range(1, 7):
            if j not in desc.compensation_links:
                comp_model.inertias[j] = pin.Inertia.Zero()
    if model == "rigid":
        kernel = _rigid_kernel(desc, pin_model, compensation)
    else:
        from .thesis2023 import thesis_kernel

        kernel = thesis_kernel(desc, inert, compensation)
    dyn = Dynamics(desc, pin_model, model, bool(compensation), kernel, comp_model)
    _CACHE[key] = dyn
    return dyn
