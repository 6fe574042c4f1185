"""Compiled (numba) recursive Newton-Euler of a revolute-Z chain over a whole sample grid.

One call runs every sample (loop over samples and links inside the compiled code), so the
cost is the arithmetic, not Python: about 0.05 ms for 301 samples (numpy kernel: 1.3 ms).
``tangents`` adds forward-mode derivatives (the exact linearisation of the same recursion)
along K directions of (theta, theta-dot, theta-ddot); a direction whose first non-zero joint
is j skips the forward tangent of links < j (the via-point directions e_j * b(t)).

Model angles in, model torques out (rad, rad/s, rad/s^2; Nm). Frames follow Pinocchio: joint
j sits at ``rot[j]``, ``pos[j]`` (3, 3), (3,) in joint frame j-1 and turns by Rz(theta_j);
link j has ``mass[j]`` [kg], centre of mass ``com[j]`` [m] and inertia about it
``inertia[j]`` [kg m^2] in joint frame j. Weight compensation subtracts, from axis
``comp_axis``, the static gravity torque of the links with ``comp_mass``/``comp_com`` there.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

GRAVITY = 9.81  # m/s^2, acting along -z of the base


@njit(cache=True)
def _v(a, j):
    return (a[j, 0], a[j, 1], a[j, 2])


@njit(cache=True)
def _put(a, j, v):
    a[j, 0] = v[0]
    a[j, 1] = v[1]
    a[j, 2] = v[2]


@njit(cache=True)
def _add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@njit(cache=True)
def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@njit(cache=True)
def _scl(s, a):
    return (s * a[0], s * a[1], s * a[2])


@njit(cache=True)
def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(cache=True)
def _zx(u):
    """z x u."""
    return (-u[1], u[0], 0.0)


@njit(cache=True)
def _rv(r, j, v):
    """r[j] v."""
    return (
        r[j, 0, 0] * v[0] + r[j, 0, 1] * v[1] + r[j, 0, 2] * v[2],
        r[j, 1, 0] * v[0] + r[j, 1, 1] * v[1] + r[j, 1, 2] * v[2],
        r[j, 2, 0] * v[0] + r[j, 2, 1] * v[1] + r[j, 2, 2] * v[2],
    )


@njit(cache=True)
def _rtv(r, j, v):
    """r[j]^T v."""
    return (
        r[j, 0, 0] * v[0] + r[j, 1, 0] * v[1] + r[j, 2, 0] * v[2],
        r[j, 0, 1] * v[0] + r[j, 1, 1] * v[1] + r[j, 2, 1] * v[2],
        r[j, 0, 2] * v[0] + r[j, 1, 2] * v[1] + r[j, 2, 2] * v[2],
    )


@njit(cache=True)
def _rzt(c, s, v):
    """Rz(theta)^T v."""
    return (c * v[0] + s * v[1], c * v[1] - s * v[0], v[2])


@njit(cache=True)
def _rz(c, s, v):
    """Rz(theta) v."""
    return (c * v[0] - s * v[1], s * v[0] + c * v[1], v[2])


@njit(cache=True)
def _kernel(rot, pos, mass, com, inertia, comp_axis, comp_mass, comp_com, g,
            th, thd, thdd, dth, dthd, dthdd, first, tau, dtau):  # fmt: skip
    """tau (N, 6) and, for K = dth.shape[0] directions, dtau (K, N, 6); inputs (N, 6), (K, N, 6)."""
    n = th.shape[0]
    kdir = dth.shape[0]
    C, S = np.empty(6), np.empty(6)
    work = np.zeros((18, 6, 3))  # per-link primal values and tangents of one sample
    W, WD, WP, WDP, A, F, NN, UP, FS, NS = (work[0], work[1], work[2], work[3], work[4], work[5],
                                            work[6], work[7], work[8], work[9])
    dW, dWD, dA, dUP, dF, dN, dFS, dNS = (work[10], work[11], work[12], work[13], work[14], work[15],
                                          work[16], work[17])
    top = -1
    for j in range(6):
        if comp_mass[j] != 0.0:
            top = j
    zero = (0.0, 0.0, 0.0)
    for k in range(n):
        # ---------------------------------------------------------------- primal, outward
        w, wd, a, up = zero, zero, (0.0, 0.0, g), (0.0, 0.0, GRAVITY)
        for j in range(6):
            c, s = np.cos(th[k, j]), np.sin(th[k, j])
            C[j], S[j] = c, s
            if j > 0:
                p = _v(pos, j)
                a = _add(a, _add(_cross(wd, p), _cross(w, _cross(w, p))))
            wp = _rzt(c, s, _rtv(rot, j, w))
            wdp = _rzt(c, s, _rtv(rot, j, wd))
            a = _rzt(c, s, _rtv(rot, j, a))
            qd = thd[k, j]
            w = (wp[0], wp[1], wp[2] + qd)
            wd = (wdp[0] + wp[1] * qd, wdp[1] - wp[0] * qd, wdp[2] + thdd[k, j])
            _put(W, j, w)
            _put(WD, j, wd)
            _put(WP, j, wp)
            _put(WDP, j, wdp)
            _put(A, j, a)
            if comp_axis >= 0:
                up = _rzt(c, s, _rtv(rot, j, up))
                _put(UP, j, up)
        # ---------------------------------------------------------------- primal, inward
        for j in range(5, -1, -1):
            w, wd, cm = _v(W, j), _v(WD, j), _v(com, j)
            acc = _add(_v(A, j), _add(_cross(wd, cm), _cross(w, _cross(w, cm))))
            f = _scl(mass[j], acc)
            nj = _add(_add(_rv(inertia, j, wd), _cross(w, _rv(inertia, j, w))), _cross(cm, f))
            if j < 5:
                fc = _rv(rot, j + 1, _rz(C[j + 1], S[j + 1], _v(F, j + 1)))
                nc = _rv(rot, j + 1, _rz(C[j + 1], S[j + 1], _v(NN, j + 1)))
                f = _add(f, fc)
                nj = _add(_add(nj, nc), _cross(_v(pos, j + 1), fc))
            _put(F, j, f)
            _put(NN, j, nj)
            tau[k, j] = nj[2]
        if comp_axis >= 0:
            for j in range(top, comp_axis - 1, -1):
                f = _scl(comp_mass[j], _v(UP, j))
                nj = _cross(_v(comp_com, j), f)
                if j < top:
                    fc = _rv(rot, j + 1, _rz(C[j + 1], S[j + 1], _v(FS, j + 1)))
                    nc = _rv(rot, j + 1, _rz(C[j + 1], S[j + 1], _v(NS, j + 1)))
                    f = _add(f, fc)
                    nj = _add(_add(nj, nc), _cross(_v(pos, j + 1), fc))
                _put(FS, j, f)
                _put(NS, j, nj)
            tau[k, comp_axis] -= NS[comp_axis, 2]
        # ---------------------------------------------------------------- tangents
        for d in range(kdir):
            f0 = first[d]
            dw, dwd, da, dup = zero, zero, zero, zero
            for j in range(f0, 6):
                c, s = C[j], S[j]
                dq = dth[d, k, j]
                if j > f0:
                    p, wpar = _v(pos, j), _v(W, j - 1)
                    da = _add(da, _add(_cross(dwd, p), _add(_cross(dw, _cross(wpar, p)),
                                                            _cross(wpar, _cross(dw, p)))))
                wp, wdp = _v(WP, j), _v(WDP, j)
                dwp = _sub(_rzt(c, s, _rtv(rot, j, dw)), _scl(dq, _zx(wp)))
                dwdp = _sub(_rzt(c, s, _rtv(rot, j, dwd)), _scl(dq, _zx(wdp)))
                da = _sub(_rzt(c, s, _rtv(rot, j, da)), _scl(dq, _zx(_v(A, j))))
                qd, dqd = thd[k, j], dthd[d, k, j]
                dw = (dwp[0], dwp[1], dwp[2] + dqd)
                dwd = (dwdp[0] + dwp[1] * qd + wp[1] * dqd, dwdp[1] - dwp[0] * qd - wp[0] * dqd,
                       dwdp[2] + dthdd[d, k, j])
                _put(dW, j, dw)
                _put(dWD, j, dwd)
                _put(dA, j, da)
                if comp_axis >= 0:
                    dup = _sub(_rzt(c, s, _rtv(rot, j, dup)), _scl(dq, _zx(_v(UP, j))))
                    _put(dUP, j, dup)
            for j in range(5, -1, -1):
                if j >= f0:
                    w, wd, cm = _v(W, j), _v(WD, j), _v(com, j)
                    dw, dwd = _v(dW, j), _v(dWD, j)
                    dacc = _add(_v(dA, j), _add(_cross(dwd, cm), _add(_cross(dw, _cross(w, cm)),
                                                                      _cross(w, _cross(dw, cm)))))
                    df = _scl(mass[j], dacc)
                    dn = _add(_add(_rv(inertia, j, dwd), _cross(dw, _rv(inertia, j, w))),
                              _add(_cross(w, _rv(inertia, j, dw)), _cross(cm, df)))
                else:
                    df, dn = zero, zero
                if j < 5:
                    c1, s1, dq1 = C[j + 1], S[j + 1], dth[d, k, j + 1]
                    dfc = _rv(rot, j + 1, _add(_rz(c1, s1, _v(dF, j + 1)),
                                               _scl(dq1, _zx(_rz(c1, s1, _v(F, j + 1))))))
                    dnc = _rv(rot, j + 1, _add(_rz(c1, s1, _v(dN, j + 1)),
                                               _scl(dq1, _zx(_rz(c1, s1, _v(NN, j + 1))))))
                    df = _add(df, dfc)
                    dn = _add(_add(dn, dnc), _cross(_v(pos, j + 1), dfc))
                _put(dF, j, df)
                _put(dN, j, dn)
                dtau[d, k, j] = dn[2]
            if comp_axis >= 0:
                for j in range(top, comp_axis - 1, -1):
                    df = _scl(comp_mass[j], _v(dUP, j)) if j >= f0 else zero
                    dn = _cross(_v(comp_com, j), df)
                    if j < top:
                        c1, s1, dq1 = C[j + 1], S[j + 1], dth[d, k, j + 1]
                        dfc = _rv(rot, j + 1, _add(_rz(c1, s1, _v(dFS, j + 1)),
                                                   _scl(dq1, _zx(_rz(c1, s1, _v(FS, j + 1))))))
                        dnc = _rv(rot, j + 1, _add(_rz(c1, s1, _v(dNS, j + 1)),
                                                   _scl(dq1, _zx(_rz(c1, s1, _v(NS, j + 1))))))
                        df = _add(df, dfc)
                        dn = _add(_add(dn, dnc), _cross(_v(pos, j + 1), dfc))
                    _put(dFS, j, df)
                    _put(dNS, j, dn)
                dtau[d, k, comp_axis] -= dNS[comp_axis, 2]


@njit(cache=True)
def _axes_kernel(rot, pos, mass, com, inertia, comp_axis, comp_mass, comp_com, g, offset, sign, q, qd, qdd,
                 tau):  # fmt: skip
    """:func:`_kernel`'s torques in controller axes: theta = offset + sign q (and its rates) in,
    sign x the model torques out (N, 6): the products :meth:`Dynamics.torques` took in numpy."""
    n = q.shape[0]
    th, thd, thdd = np.empty((n, 6)), np.empty((n, 6)), np.empty((n, 6))
    for k in range(n):
        for i in range(6):
            th[k, i] = offset[i] + sign[i] * q[k, i]
            thd[k, i] = sign[i] * qd[k, i]
            thdd[k, i] = sign[i] * qdd[k, i]
    none = np.zeros((0, n, 6))
    model = np.empty((n, 6))
    _kernel(rot, pos, mass, com, inertia, comp_axis, comp_mass, comp_com, g, th, thd, thdd, none, none, none,
            np.zeros(0, dtype=np.int64), model, np.empty((0, n, 6)))
    for k in range(n):
        for i in range(6):
            tau[k, i] = model[k, i] * sign[i]


def _plain(x, shape) -> np.ndarray:
    """``x`` broadcast to ``shape`` as a writable C-contiguous float64 array (copied only if needed)."""
    x = np.asarray(x)
    if x.shape != shape:
        x = np.broadcast_to(x, shape)
    return np.require(x, np.float64, ["C", "W"])


_NO_DIRS = np.zeros((0, 1, 6))
_NO_FIRST = np.zeros(0, dtype=np.int64)


@dataclass(frozen=True, eq=False)
class FastRnea:
    """Constants of the chain (see the module docstring) and the compiled calls on them."""

    rot: np.ndarray  # (6, 3, 3)
    pos: np.ndarray  # (6, 3) [m]
    mass: np.ndarray  # (6,) [kg]
    com: np.ndarray  # (6, 3) [m]
    inertia: np.ndarray  # (6, 3, 3) [kg m^2]
    comp_axis: int = -1  # 0-based compensated axis, -1: none
    comp_mass: np.ndarray = field(default_factory=lambda: np.zeros(6))  # (6,) [kg], 0: not carried
    comp_com: np.ndarray = field(default_factory=lambda: np.zeros((6, 3)))  # (6, 3) [m]

    @classmethod
    def from_model(cls, model, comp_model=None, comp_axis: int | None = None) -> FastRnea:
        """From a 6-joint revolute-Z Pinocchio model (and the compensated links' model).

        The joint placements may be any rigid transforms (DH or URDF origins); the joints must be
        revolute about their own z (a URDF chain is brought to that form by :mod:`.urdf`).
        """
        kinds = [model.joints[j].shortname() for j in range(1, model.njoints)]
        if kinds != ["JointModelRZ"] * 6:
            raise ValueError(f"FastRnea needs six revolute-Z joints, got {kinds}")

        def inertias(m):
            ins = [m.inertias[j] for j in range(1, 7)]
            return tuple(np.array([getattr(i, name) for i in ins], dtype=float)
                         for name in ("mass", "lever", "inertia"))

        mass, com, inertia = inertias(model)
        rot = np.array([model.jointPlacements[j].rotation for j in range(1, 7)], dtype=float)
        pos = np.array([model.jointPlacements[j].translation for j in range(1, 7)], dtype=float)
        if comp_model is None or comp_axis is None:
            return cls(rot, pos, mass, com, inertia)
        cmass, ccom, _ = inertias(comp_model)
        return cls(rot, pos, mass, com, inertia, int(comp_axis), cmass, ccom)

    def _run(self, th, thd, thdd, dth=_NO_DIRS, dthd=_NO_DIRS, dthdd=_NO_DIRS, first=None, gravity=True):
        # writable C float arrays: one compiled signature (numba types read-only views apart)
        shape = np.broadcast_shapes(np.shape(th), np.shape(thd), np.shape(thdd))
        th, thd, thdd = (_plain(x, shape) for x in (th, thd, thdd))
        n = th.shape[0]
        k = np.broadcast_shapes(dth.shape, dthd.shape, dthdd.shape)[0]
        if k:
            dth, dthd, dthdd = (_plain(x, (k, n, 6)) for x in (dth, dthd, dthdd))
            if first is None:
                nonzero = (dth != 0).any(axis=1) | (dthd != 0).any(axis=1) | (dthdd != 0).any(axis=1)
                first = np.where(nonzero.any(axis=1), nonzero.argmax(axis=1), 6)
            first = np.ascontiguousarray(first, dtype=np.int64)
        else:
            dth = dthd = dthdd = np.zeros((0, n, 6))
            first = _NO_FIRST
        tau = np.empty((n, 6))
        dtau = np.empty((k, n, 6))
        _kernel(self.rot, self.pos, self.mass, self.com, self.inertia, self.comp_axis, self.comp_mass,
                self.comp_com, GRAVITY if gravity else 0.0, th, thd, thdd, dth, dthd, dthdd, first, tau, dtau)
        return tau, dtau

    def torques(self, th, thd, thdd) -> np.ndarray:
        """Model torques (N, 6) [Nm] for theta, theta-dot, theta-ddot (N, 6)."""
        return self._run(th, thd, thdd)[0]

    def axes_torques(self, offset_rad, sign, q, qd, qdd) -> np.ndarray:
        """Torques (N, 6) [Nm] in controller axes: ``sign`` x :meth:`torques` at theta =
        ``offset_rad`` + ``sign`` q, ``sign`` qd, ``sign`` qdd (q, qd, qdd (N, 6) float64), in one
        compiled call (the same products in the same order)."""
        q, qd, qdd = (np.ascontiguousarray(x, dtype=np.float64) for x in (q, qd, qdd))
        tau = np.empty(q.shape)
        _axes_kernel(self.rot, self.pos, self.mass, self.com, self.inertia, self.comp_axis, self.comp_mass,
                     self.comp_com, GRAVITY, offset_rad, sign, q, qd, qdd, tau)
        return tau

    def tangents(self, th, thd, thdd, dth, dthd, dthdd, first=None) -> tuple[np.ndarray, np.ndarray]:
        """Torques (N, 6) and their directional derivatives (K, N, 6) along (K, N, 6) directions.

        ``first`` (K,) may name, per direction, the first joint with a non-zero entry (found from
        the directions when not given); a wrong hint gives wrong results.
        """
        return self._run(th, thd, thdd, np.asarray(dth, float), np.asarray(dthd, float),
                         np.asarray(dthdd, float), first)

    def derivatives(self, th, thd, thdd) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """dtau/dtheta, dtau/dtheta-dot, dtau/dtheta-ddot (N, 6, 6), [k, i, j] = d tau_i / d x_j."""
        n = np.broadcast_shapes(np.shape(th), np.shape(thd), np.shape(thdd))[0]
        eye = np.broadcast_to(np.eye(6)[:, None, :], (6, n, 6))
        zero = np.zeros((6, n, 6))
        _, d = self.tangents(th, thd, thdd, np.concatenate((eye, zero, zero)),
                             np.concatenate((zero, eye, zero)), np.concatenate((zero, zero, eye)),
                             np.tile(np.arange(6), 3))
        d = d.reshape(3, 6, n, 6).transpose(0, 2, 3, 1)  # (3, N, i, j)
        return d[0], d[1], d[2]


def warm_up() -> None:
    """Compile (or load from the cache) the kernels once, e.g. in a worker's initializer."""
    eye = np.broadcast_to(np.eye(3), (6, 3, 3)).copy()
    z = np.zeros((1, 6))
    fast = FastRnea(eye, np.zeros((6, 3)), np.ones(6), np.zeros((6, 3)), eye, 1, np.ones(6), np.zeros((6, 3)))
    fast.tangents(z, z, z, z[None], z[None], z[None])
    fast.axes_torques(np.zeros(6), np.ones(6), z, z, z)
