"""KUKA frames: X, Y, Z [mm] and A, B, C [deg] with R = Rz(A) · Ry(B) · Rx(C).

A frame is a :class:`krlopt.krl.model.Frame`, any object with ``x y z a b c`` attributes, a
6-sequence ``(x, y, z, a, b, c)`` or an ``(N, 6)`` array; matrices are homogeneous ``(4, 4)``
(or ``(N, 4, 4)``) with the translation in mm.
"""

from __future__ import annotations

import numpy as np

_KEYS = ("x", "y", "z", "a", "b", "c")
# Below this cos(B) the A and C axes coincide (B = ±90): A takes the whole turn, C = 0.
_GIMBAL_EPS = 1e-12


def frame_values(frame) -> np.ndarray:
    """``(6,)`` (or ``(N, 6)``) float array ``x, y, z, a, b, c`` from any accepted frame form."""
    if frame is None:
        return np.zeros(6)
    if all(hasattr(frame, k) for k in _KEYS):
        return np.array([float(getattr(frame, k)) for k in _KEYS])
    values = np.asarray(frame, dtype=float)
    if values.shape[-1:] != (6,) or values.ndim > 2:
        raise ValueError(f"a frame needs 6 values x, y, z, a, b, c, got shape {values.shape}")
    return values


def rot_x(angle_rad: float) -> np.ndarray:
    """(3, 3) rotation about x by ``angle_rad``."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_z(angle_rad: float) -> np.ndarray:
    """(3, 3) rotation about z by ``angle_rad``."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_abc(a_deg, b_deg, c_deg) -> np.ndarray:
    """``Rz(A) · Ry(B) · Rx(C)`` for scalars (3, 3) or arrays of shape S (S + (3, 3))."""
    a, b, c = (np.radians(np.asarray(v, dtype=float)) for v in (a_deg, b_deg, c_deg))
    ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    rot = np.empty(np.broadcast(a, b, c).shape + (3, 3))
    rot[..., 0, 0] = ca * cb
    rot[..., 0, 1] = ca * sb * sc - sa * cc
    rot[..., 0, 2] = ca * sb * cc + sa * sc
    rot[..., 1, 0] = sa * cb
    rot[..., 1, 1] = sa * sb * sc + ca * cc
    rot[..., 1, 2] = sa * sb * cc - ca * sc
    rot[..., 2, 0] = -sb
    rot[..., 2, 1] = cb * sc
    rot[..., 2, 2] = cb * cc
    return rot


def frame_to_matrix(frame) -> np.ndarray:
    """Homogeneous ``(4, 4)`` matrix of a frame (``(N, 4, 4)`` for an ``(N, 6)`` array)."""
    v = frame_values(frame)
    out = np.zeros(v.shape[:-1] + (4, 4))
    out[..., :3, :3] = rotation_abc(v[..., 3], v[..., 4], v[..., 5])
    out[..., :3, 3] = v[..., :3]
    out[..., 3, 3] = 1.0
    return out


def rotation_to_abc(rot) -> np.ndarray:
    """A, B, C [deg] of rotation matrices ``(..., 3, 3)`` -> ``(..., 3)``.

    A and C lie in (-180, 180], B in [-90, 90]. At B = ±90 (gimbal lock) C is 0 and A carries
    the rotation about the common axis. C is taken from the matrix with A already removed, so
    the angles rebuild the matrix to rounding also close to the lock.
    """
    r = np.asarray(rot, dtype=float)
    cos_b = np.hypot(r[..., 0, 0], r[..., 1, 0])
    locked = cos_b < _GIMBAL_EPS
    a = np.where(locked, np.arctan2(-r[..., 0, 1], r[..., 1, 1]), np.arctan2(r[..., 1, 0], r[..., 0, 0]))
    ca, sa = np.cos(a), np.sin(a)
    # M = Rz(-A) · R = Ry(B) · Rx(C)
    m00 = ca * r[..., 0, 0] + sa * r[..., 1, 0]
    m11 = -sa * r[..., 0, 1] + ca * r[..., 1, 1]
    m12 = -sa * r[..., 0, 2] + ca * r[..., 1, 2]
    b = np.arctan2(-r[..., 2, 0], m00)
    c = np.arctan2(-m12, m11)
    return wrap180(np.degrees(np.stack([a, b, c], axis=-1)))


def matrix_to_frame(matrix) -> tuple[float, float, float, float, float, float]:
    """``(x, y, z, a, b, c)`` (mm, deg) of one homogeneous ``(4, 4)`` matrix."""
    m = np.asarray(matrix, dtype=float)
    if m.shape != (4, 4):
        raise ValueError(f"matrix_to_frame needs a (4, 4) matrix, got shape {m.shape}")
    return tuple(float(v) for v in matrices_to_frames(m))


def matrices_to_frames(matrices) -> np.ndarray:
    """``(..., 6)`` frames x, y, z, a, b, c of homogeneous matrices ``(..., 4, 4)``."""
    m = np.asarray(matrices, dtype=float)
    return np.concatenate([m[..., :3, 3], rotation_to_abc(m[..., :3, :3])], axis=-1)


def as_matrix(frame_or_matrix) -> np.ndarray:
    """A ``(4, 4)`` matrix as it is, anything else through :func:`frame_to_matrix`; None: identity."""
    if frame_or_matrix is None:
        return np.eye(4)
    arr = None if hasattr(frame_or_matrix, "x") else np.asarray(frame_or_matrix, dtype=float)
    if arr is not None and arr.shape[-2:] == (4, 4):
        return arr
    return frame_to_matrix(frame_or_matrix)


def compose(*frames) -> np.ndarray:
    """Product ``F1 · F2 · ...`` of frames or matrices (broadcast over leading axes)."""
    out = np.eye(4)
    for f in frames:
        out = out @ as_matrix(f)
    return out


def invert(frame_or_matrix) -> np.ndarray:
    """Inverse of a rigid transform ``(..., 4, 4)``: ``[R^T, -R^T p]``."""
    m = as_matrix(frame_or_matrix)
    out = np.zeros(m.shape)
    rt = np.swapaxes(m[..., :3, :3], -1, -2)
    out[..., :3, :3] = rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", rt, m[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def wrap180(deg) -> np.ndarray:
    """Angles [deg] into (-180, 180]."""
    wrapped = np.mod(np.asarray(deg, dtype=float) + 180.0, 360.0) - 180.0
    return np.where(wrapped <= -180.0, wrapped + 360.0, wrapped)
