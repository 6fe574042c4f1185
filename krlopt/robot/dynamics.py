"""Inverse dynamics of the arm, vectorised over samples: torques, gravity, derivatives, energy.

Everything here is in CONTROLLER axes A1..A6 (rad, rad/s, rad/s^2 in; Nm out), with the sign
chosen so that P_i = tau_i * qd_i is the mechanical power of axis i: angles go to the model as
theta = sign * A + offset and torques come back multiplied by ``sign``.

Implementation (``benchmarks/bench_dynamics.py``, 301 samples, shared 2-core box):
- rigid ``torques``, ``jvp``, ``derivatives``: the compiled RNEA of :mod:`.fast_rnea` (numba,
  all samples in one call; forward-mode tangents): about 0.1 ms for torques, 0.5 ms for the
  6 via-point directions, 1.5 ms for all 18 derivative directions. The per-sample ``pin.rnea``
  loop (``torques_reference``, 1.0 ms) and ``pin.computeRNEADerivatives`` loop
  (``derivatives_reference``, 2.3 ms) stay as the baseline and the second implementation.
- the numpy recursion ``RigidKernel`` (1.3 ms, no per-sample loop) is a third implementation:
  ``derivatives_complex_step`` differentiates it by complex step (exact to rounding); the
  ``thesis2023`` variant has its own numpy kernel and uses complex step for ``jvp``.
- A URDF robot (a side file with ``[urdf]``) has the same revolute-Z chain form (see
  :mod:`.urdf`: general joint placements, axes turned to z), so the compiled kernel, the numpy
  kernel and the reference loops all serve it unchanged; only ``thesis2023`` needs a DH robot.
- Weight compensation (description ``[compensation]``): the static gravity torque that the
  listed links (2 and 3) cause at the listed axis (2) is subtracted from that axis' torque,
  computed in the same recursion (not the wrist links, not the payload).
- Joint friction (description ``[friction]``, :mod:`.friction`, rigid model only, on by default):
  tau + tau_f(qd) in ``torques`` and every derivative (``jvp``, ``derivatives``, the reference
  and complex-step paths), so the optimiser's gradients stay exact; tau_f depends on qd only.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import RobotError
from ..krl.model import Load
from .description import RobotDescription, load_robot
from .fast_rnea import FastRnea
from .friction import Friction, load_friction
from .payload import load_inertia
from .pinocchio_model import build_model

GRAVITY = 9.81  # m/s^2, acting along -z of the base
MODELS = ("rigid", "thesis2023")
_H = 1e-30  # complex step


# Vectors are tuples of three components; a component is an array (M,) or a Python float,
# and exact zeros (the many zero entries of DH placements) are skipped, not computed.


def _is0(x) -> bool:
    return type(x) is float and x == 0.0


def _add(*xs):
    out = 0.0
    for x in xs:
        if not _is0(x):
            out = x if _is0(out) else out + x
    return out


def _sub(a, b):
    if _is0(b):
        return a
    return -b if _is0(a) else a - b


def _mul(a, b):
    if _is0(a) or _is0(b):
        return 0.0
    if type(a) is float and abs(a) == 1.0:
        return b if a > 0 else -b
    if type(b) is float and abs(b) == 1.0:
        return a if b > 0 else -a
    return a * b


def _cross(a, b):
    return (
        _sub(_mul(a[1], b[2]), _mul(a[2], b[1])),
        _sub(_mul(a[2], b[0]), _mul(a[0], b[2])),
        _sub(_mul(a[0], b[1]), _mul(a[1], b[0])),
    )


def _vadd(*vs):
    return tuple(_add(*(v[k] for v in vs)) for k in range(3))


def _scale(x, v):
    return tuple(_mul(x, c) for c in v)


def _matvec(m, v):
    """Constant matrix (tuple of 3 row tuples) times vector."""
    return tuple(_add(*(_mul(m[r][k], v[k]) for k in range(3))) for r in range(3))


def _rzt(c, s, u):
    """Rz(theta)^T u."""
    return (_add(_mul(c, u[0]), _mul(s, u[1])), _sub(_mul(c, u[1]), _mul(s, u[0])), u[2])


def _rz(c, s, u):
    """Rz(theta) u."""
    return (_sub(_mul(c, u[0]), _mul(s, u[1])), _add(_mul(s, u[0]), _mul(c, u[1])), u[2])


def _const(v):
    """A constant array as nested tuples of floats, with near-0 and near-+-1 entries snapped."""
    v = np.asarray(v, dtype=float)
    if v.ndim > 1:
        return tuple(_const(row) for row in v)
    snap = [next((r for r in (0.0, 1.0, -1.0) if abs(x - r) < 1e-12), float(x)) for x in v]
    return tuple(snap)


@dataclass(frozen=True)
class RigidKernel:
    """Numpy RNEA of a chain of revolute-Z joints (model angles theta, rad), vectorised.

    Per joint j: placement rotation ``rot[j]`` (3,3) and translation ``pos[j]`` (3,) in the
    parent joint frame; mass ``mass[j]``, centre of mass ``com[j]`` and inertia about it
    ``inertia[j]`` in joint frame j (all constants, nested tuples). ``comp`` = (axis index,
    link indices) of the weight compensation, or None; ``comp_mass``/``comp_com`` the links'
    masses and centres of mass the compensation carries (without the payload, which link 6 of
    the model includes; default: ``mass``/``com``).
    """

    rot: tuple
    pos: tuple
    mass: tuple
    com: tuple
    inertia: tuple
    comp: tuple[int, tuple[int, ...]] | None = None
    comp_mass: tuple | None = None
    comp_com: tuple | None = None

    @classmethod
    def from_model(cls, model: pin.Model, comp=None, comp_model: pin.Model | None = None) -> RigidKernel:
        """From the Pinocchio model; ``comp_model`` (default ``model``) holds the links the
        compensation carries (the model without the payload)."""
        ins = [model.inertias[j] for j in range(1, 7)]
        cins = ins if comp_model is None else [comp_model.inertias[j] for j in range(1, 7)]
        return cls(
            tuple(_const(model.jointPlacements[j].rotation) for j in range(1, 7)),
            tuple(_const(model.jointPlacements[j].translation) for j in range(1, 7)),
            tuple(float(i.mass) for i in ins),
            tuple(_const(i.lever) for i in ins),
            tuple(_const(i.inertia) for i in ins),
            comp,
            tuple(float(i.mass) for i in cins),
            tuple(_const(i.lever) for i in cins),
        )

    def __call__(self, th, thd, thdd, gravity: bool = True):
        """Model joint torques (6, M) for theta, theta-dot, theta-ddot (6, M) (real or complex)."""
        cos, sin = np.cos(th), np.sin(th)
        w = wd = (0.0, 0.0, 0.0)
        a = (0.0, 0.0, GRAVITY if gravity else 0.0)
        up = (0.0, 0.0, GRAVITY)
        forces, moments, ups = [], [], []
        for j in range(6):
            c, s, rot_t = cos[j], sin[j], tuple(zip(*self.rot[j], strict=True))
            if j:
                p = self.pos[j]
                a = _vadd(a, _cross(wd, p), _cross(w, _cross(w, p)))
            wp = _rzt(c, s, _matvec(rot_t, w))
            wdp = _rzt(c, s, _matvec(rot_t, wd))
            a = _rzt(c, s, _matvec(rot_t, a))
            w = (wp[0], wp[1], _add(wp[2], thd[j]))
            wd = (_add(wdp[0], _mul(wp[1], thd[j])), _sub(wdp[1], _mul(wp[0], thd[j])), _add(wdp[2], thdd[j]))
            cm, inert = self.com[j], self.inertia[j]
            acc = _vadd(a, _cross(wd, cm), _cross(w, _cross(w, cm)))
            forces.append(_scale(self.mass[j], acc))
            moments.append(_vadd(_matvec(inert, wd), _cross(w, _matvec(inert, w))))
            if self.comp is not None:
                up = _rzt(c, s, _matvec(rot_t, up))
                ups.append(up)
        tau = np.empty_like(th)
        f = n = None
        for j in range(5, -1, -1):
            fj = forces[j]
            nj = _vadd(moments[j], _cross(self.com[j], fj))
            if f is not None:
                fj, nj = self._add_child(j, cos, sin, f, n, fj, nj)
            f, n = fj, nj
            tau[j] = n[2]
        if self.comp is not None:
            tau[self.comp[0]] = tau[self.comp[0]] - self._static(ups, cos, sin)
        return tau

    def _add_child(self, j, cos, sin, f, n, fj, nj):
        """Link j's force and moment plus what link j + 1 (force f, moment n) exerts on it."""
        fc = _matvec(self.rot[j + 1], _rz(cos[j + 1], sin[j + 1], f))
        nc = _matvec(self.rot[j + 1], _rz(cos[j + 1], sin[j + 1], n))
        return _vadd(fj, fc), _vadd(nj, nc, _cross(self.pos[j + 1], fc))

    def _static(self, ups, cos, sin):
        """Static gravity torque (M,) that the compensated links cause at the compensated axis."""
        axis, links = self.comp
        mass = self.mass if self.comp_mass is None else self.comp_mass
        com = self.com if self.comp_com is None else self.comp_com
        f = n = None
        for j in range(max(links), axis - 1, -1):
            fj = _scale(mass[j], ups[j]) if j in links else (0.0, 0.0, 0.0)
            nj = _cross(com[j], fj)
            if f is not None:
                fj, nj = self._add_child(j, cos, sin, f, n, fj, nj)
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
    fast: FastRnea | None = field(default=None, repr=False)  # compiled kernel (rigid model only)
    friction: Friction | None = field(default=None, repr=False)  # joint friction (rigid model only)

    @staticmethod
    def _stack(*arrays):
        arrs = [np.asarray(x, dtype=float) for x in arrays]
        n = np.broadcast_shapes(*(x.shape for x in arrs))
        if len(n) != 2 or n[1] != 6:
            raise ValueError(f"joint arrays must have shape (N, 6), got {n}")
        return [np.broadcast_to(x, n) for x in arrs]

    def torques(self, q, qd, qdd) -> np.ndarray:
        """Axis torques (N, 6) [Nm] for q (N, 6) [rad], qd [rad/s], qdd [rad/s^2]."""
        plain = all(isinstance(x, np.ndarray) and x.dtype == np.float64 and x.ndim == 2 and x.shape[1] == 6
                    and x.shape == q.shape for x in (q, qd, qdd))
        if not plain:  # a sampled motion's arrays need no broadcasting (the search's hot path)
            q, qd, qdd = self._stack(q, qd, qdd)
        if self.fast is not None:
            tau = self.fast.axes_torques(*self._axes_map(), q, qd, qdd)
        else:
            tau = self.kernel(q.T, qd.T, qdd.T).T
        return tau if self.friction is None else tau + self.friction.torque(qd)

    def with_friction(self, friction: Friction | None) -> Dynamics:
        """The same arm with other joint friction (None: rigid), sharing the models and kernels:
        friction is a term added after the RNEA (tau + tau_f(qd)), so a friction fit or a
        friction variant costs no model build (rigid model only)."""
        if friction is not None and self.variant != "rigid":
            raise RobotError("joint friction exists for the rigid model only")
        return dataclasses.replace(self, friction=friction)

    def friction_torques(self, qd) -> np.ndarray:
        """The friction part (N, 6) [Nm] of :meth:`torques` (zeros without friction)."""
        qd = np.asarray(qd, dtype=float)
        return np.zeros_like(qd) if self.friction is None else self.friction.torque(qd)

    def gravity(self, q) -> np.ndarray:
        """Static torques (N, 6) [Nm] holding the arm at q (N, 6) [rad] (with compensation)."""
        q = np.asarray(q, dtype=float)
        z = np.zeros_like(q)
        return self.torques(q, z, z)

    def jvp(self, q, qd, qdd, dq, dqd, dqdd, first=None) -> np.ndarray:
        """Directional derivatives (K, N, 6) of the torques along K directions (K, N, 6) each.

        ``first`` (K,): optional hint, the first axis each direction moves (see FastRnea.tangents).
        """
        return self.torques_jvp(q, qd, qdd, dq, dqd, dqdd, first)[1]

    def torques_jvp(self, q, qd, qdd, dq, dqd, dqdd, first=None) -> tuple[np.ndarray, np.ndarray]:
        """Torques (N, 6) and :meth:`jvp` (K, N, 6) in one pass."""
        if self.fast is None:
            return self.torques(q, qd, qdd), self._jvp_complex_step(q, qd, qdd, dq, dqd, dqdd)
        q, qd, qdd = self._stack(q, qd, qdd)
        s = self.desc.sign
        dirs = (s * np.asarray(x, dtype=float) for x in (dq, dqd, dqdd))
        tau, dtau = self.fast.tangents(*self._to_model(q, qd, qdd), *dirs, first=first)
        tau, dtau = tau * s, dtau * s
        if self.friction is not None:
            tau = tau + self.friction.torque(qd)
            dtau = dtau + self.friction.slope(qd) * np.asarray(dqd, dtype=float)
        return tau, dtau

    def _jvp_complex_step(self, q, qd, qdd, dq, dqd, dqdd) -> np.ndarray:
        """:meth:`jvp` by complex step through the numpy kernel."""
        q, qd, qdd = self._stack(q, qd, qdd)
        dq, dqd, dqdd = (np.asarray(x, dtype=float) for x in (dq, dqd, dqdd))
        k = np.broadcast_shapes(dq.shape, dqd.shape, dqdd.shape)[0]
        n = q.shape[0]

        def pert(x, dx):
            z = np.broadcast_to(x, (k, n, 6)) + 1j * _H * np.broadcast_to(dx, (k, n, 6))
            return z.reshape(k * n, 6).T

        qd_c = pert(qd, dqd)
        tau = self.kernel(pert(q, dq), qd_c, pert(qdd, dqdd))
        if self.friction is not None:
            tau = tau + self.friction.torque(qd_c.T).T
        return (tau.imag / _H).T.reshape(k, n, 6)

    def derivatives(self, q, qd, qdd) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """dtau/dq, dtau/dqd, dtau/dqdd, each (N, 6, 6) with [k, i, j] = d tau_i / d x_j."""
        if self.fast is None:
            return self.derivatives_complex_step(q, qd, qdd)
        q, qd, qdd = self._stack(q, qd, qdd)
        s = self.desc.sign
        scale = s[:, None] * s[None, :]  # d(s_i tau_i)/d(A_j) = s_i dtau_i/dtheta_j s_j
        dq, dqd, dqdd = (d * scale for d in self.fast.derivatives(*self._to_model(q, qd, qdd)))
        return dq, self._add_friction_slope(dqd, qd), dqdd

    def _add_friction_slope(self, dqd, qd):
        """dtau/dqd (N, 6, 6) plus friction's diagonal d tau_f,i / d qd_i."""
        if self.friction is None:
            return dqd
        idx = np.arange(6)
        dqd = np.array(dqd, dtype=float)
        dqd[:, idx, idx] += self.friction.slope(qd)
        return dqd

    def derivatives_complex_step(self, q, qd, qdd) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`derivatives` by complex-step differentiation of the numpy kernel (18 directions)."""
        q, qd, qdd = self._stack(q, qd, qdd)
        n = q.shape[0]
        eye = np.eye(6)[:, None, :]  # (6, 1, 6)
        zero = np.zeros((6, 1, 6))
        dirs_q = np.concatenate((eye, zero, zero))
        dirs_qd = np.concatenate((zero, eye, zero))
        dirs_qdd = np.concatenate((zero, zero, eye))
        d = self._jvp_complex_step(q, qd, qdd, dirs_q, dirs_qd, dirs_qdd)  # (18, N, 6)
        d = d.reshape(3, 6, n, 6).transpose(0, 2, 3, 1)  # (3, N, i, j)
        return d[0], d[1], d[2]

    def potential_energy(self, q) -> np.ndarray:
        """Potential energy (N,) [J] of links and payload at q (N, 6) (rigid model, no cylinder)."""
        th = self._theta(np.atleast_2d(np.asarray(q, dtype=float)))
        data = self.model.createData()
        out = np.empty(len(q))
        for k, x in enumerate(th):  # not a hot path: tests and diagnostics only
            out[k] = pin.computePotentialEnergy(self.model, data, x)
        return out

    def _axes_map(self) -> tuple[np.ndarray, np.ndarray]:
        """np.radians(desc.offset_deg) and desc.sign as :meth:`_theta` uses them (C float64 (6,)),
        computed once per description object."""
        cached = self.__dict__.get("_axes_map_of")
        if cached is None or cached[0] is not self.desc:
            offset = np.ascontiguousarray(np.radians(self.desc.offset_deg), dtype=float)
            sign = np.ascontiguousarray(np.broadcast_to(np.asarray(self.desc.sign, dtype=float), (6,)))
            cached = self.__dict__["_axes_map_of"] = (self.desc, offset, sign)
        return cached[1], cached[2]

    def _theta(self, q):
        """Model joint angles [rad] from controller axes q [rad]: sign * q + offset."""
        return np.radians(self.desc.offset_deg) + self.desc.sign * q

    def _to_model(self, q, qd, qdd):
        sign = self.desc.sign
        return self._theta(q), sign * qd, sign * qdd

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
        return out * self.desc.sign + self.friction_torques(qd)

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
        return dq * scale, self._add_friction_slope(dv * scale, qd), da * scale


def _rigid_kernel(desc: RobotDescription, model: pin.Model, comp_model: pin.Model | None):
    comp = None
    if comp_model is not None:
        comp = (int(desc.compensation_axis) - 1, tuple(int(i) - 1 for i in desc.compensation_links))
    inner = RigidKernel.from_model(model, comp, comp_model)
    sign = desc.sign[:, None]
    off = np.radians(desc.offset_deg)[:, None]

    def kernel(q, qd, qdd):
        return sign * inner(off + sign * q, sign * qd, sign * qdd)

    return kernel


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
    friction: bool = True,
) -> Dynamics:
    """The (cached) :class:`Dynamics` of a robot; ``model`` is ``rigid`` or ``thesis2023``.

    ``friction``: add the description's ``[friction]`` (rigid model only; thesis2023 never has it,
    nor a description without the section); ``False`` is the first-wave rigid model.

    ``inertia`` names an inertial set of the description (default: its default set);
    ``payload`` is a KRL load on the flange (``M -1``: the rated payload, with a warning).
    """
    if model not in MODELS:
        raise RobotError(f"unknown dynamics model {model!r} (known: {', '.join(MODELS)})")
    desc = robot if isinstance(robot, RobotDescription) else load_robot(robot)
    if model == "thesis2023" and (desc.urdf_path is not None or not desc.has_dh):
        raise RobotError(f"{desc.name}: the thesis2023 model exists for DH robots only (it reproduces "
                         "the thesis' DH code); use --model rigid")
    inert = desc.inertia(inertia)
    fric = load_friction(desc) if friction and model == "rigid" else None
    # keyed by the description object (load_robot caches one per file; the cached Dynamics holds
    # it, so its id stays unique): another object with the same path and name but other contents
    # (dataclasses.replace, a caller's own) must not get this one's model, limits or mapping.
    # Friction is applied after the RNEA (Dynamics.with_friction) and needs no build of its own.
    # The models themselves depend on the arm only (every field but ``raw``): descriptions that
    # differ in raw alone ([motion], [friction]: the controller variants) share one build
    rest = (inert.name, _payload_key(payload), bool(compensation), model)
    key = (id(desc),) + rest + (None if fric is None else fric.key(),)
    hit = _CACHE.get(key)
    if hit is not None and hit.desc is desc:
        return hit
    arm = _arm_key(desc)
    core = _CORES.get((arm,) + rest)
    if core is None or _arm_key(core.desc) != arm:  # the core holds its desc: the ids stay unique
        core = _CORES[(arm,) + rest] = _build_core(desc, inert, payload, compensation, model)
    dyn = dataclasses.replace(core, desc=desc, friction=fric)
    _CACHE[key] = dyn
    return dyn


_CORES: dict[tuple, Dynamics] = {}
_ARM_FIELDS = tuple(f.name for f in dataclasses.fields(RobotDescription) if f.name != "raw")


def _arm_key(desc: RobotDescription) -> tuple:
    """The identity of everything but ``raw`` of a description (the objects, not their values:
    dataclasses.replace of raw alone keeps them, any other change makes a new object)."""
    return tuple(id(getattr(desc, name)) for name in _ARM_FIELDS)


def _build_core(desc, inert, payload, compensation: bool, model: str) -> Dynamics:
    """The frictionless :class:`Dynamics`: Pinocchio models and the kernels."""
    pin_model = build_model(desc, inert, load_inertia(payload, desc) if payload is not None else None)
    comp_model = None
    if compensation and desc.compensation_axis is not None:
        comp_model = build_model(desc, inert)
        for j in range(1, 7):
            if j not in desc.compensation_links:
                comp_model.inertias[j] = pin.Inertia.Zero()
    fast = None
    if model == "rigid":
        kernel = _rigid_kernel(desc, pin_model, comp_model)
        axis = None if comp_model is None else int(desc.compensation_axis) - 1
        fast = FastRnea.from_model(pin_model, comp_model, axis)
    else:
        from .thesis2023 import thesis_kernel

        kernel = thesis_kernel(desc, inert, compensation)
    return Dynamics(desc, pin_model, model, bool(compensation), kernel, comp_model, fast, None)
