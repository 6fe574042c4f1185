"""A robot arm from a URDF: the six arm joints as a revolute-Z Pinocchio chain.

The URDF is read with Pinocchio (``buildModelFromXML``); joints that are not among the six
named ones (grippers, tracks, ...) are locked at their neutral value and their links merged
(``buildReducedModel``). Each of the six joints must be revolute (any axis; ``continuous`` is
fine) and each the child of the one before, in the order given. The chain is then rewritten
with revolute-Z joints: joint j's frame is turned by a constant Q_j with Q_j e_z = axis_j, so
the placement becomes Q_{j-1}^T M_j Q_j, the inertia and the frames on it are expressed in the
turned frame, and the joint variable (the URDF's joint value, rad) is unchanged. That is the
form :mod:`.fast_rnea` and :class:`.dynamics.RigidKernel` compute on (any placement, Z joints).

The URDF's root link is ROBROOT; gravity is set by :func:`.pinocchio_model.build_model`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import RobotError
from .chain import dh_flange_matrices, format_axes


@dataclass(frozen=True, eq=False)
class UrdfArm:
    """The six-joint revolute-Z chain of a URDF (see the module docstring).

    ``model``: Pinocchio model, joints 1..6 = the URDF joints ``joints``, with the URDF's link
    inertias and a ``flange`` frame on joint 6 (the URDF frame ``flange_name``).
    """

    path: Path
    joints: tuple[str, ...]
    flange_name: str
    model: pin.Model

    def placements_mm(self) -> np.ndarray:
        """(6, 4, 4) joint placements (joint j in joint j-1; joint 1 in ROBROOT), translation in mm."""
        out = np.array([self.model.jointPlacements[j].homogeneous for j in range(1, 7)])
        out[:, :3, 3] *= 1000.0
        return out

    def flange_mm(self) -> np.ndarray:
        """(4, 4) flange frame in joint frame 6, translation in mm."""
        out = np.array(self.model.frames[self.model.getFrameId("flange")].placement.homogeneous)
        out[:3, 3] *= 1000.0
        return out

    def inertials(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Masses (6,) [kg], centres of mass (6, 3) [mm] and inertias about them (6, 6) [kg m^2]
        as (xx, xy, xz, yy, yz, zz), each in its (turned) joint frame."""
        ins = [self.model.inertias[j] for j in range(1, 7)]
        mass = np.array([i.mass for i in ins], dtype=float)
        com = np.array([i.lever for i in ins], dtype=float) * 1000.0
        six = np.array([[m[0, 0], m[0, 1], m[0, 2], m[1, 1], m[1, 2], m[2, 2]]
                        for m in (np.asarray(i.inertia) for i in ins)])
        return mass, com, six


def _z_to(axis: np.ndarray) -> np.ndarray:
    """A rotation (3, 3) taking e_z to the unit vector ``axis`` (Rodrigues; Rx(pi) for -z)."""
    a = axis / np.linalg.norm(axis)
    v = np.cross([0.0, 0.0, 1.0], a)
    s, c = np.linalg.norm(v), a[2]
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]]) / s
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def _read(path: Path) -> pin.Model:
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise RobotError(f"{path}: cannot read URDF: {exc}") from None
    try:
        return pin.buildModelFromXML(text)
    except (RuntimeError, ValueError) as exc:
        raise RobotError(f"{path}: not a URDF Pinocchio can read: {exc}") from None


def _reduce(model: pin.Model, path: Path, joints: tuple[str, ...]) -> pin.Model:
    """The model with every joint except ``joints`` locked at its neutral value."""
    known = [model.names[j] for j in range(1, model.njoints)]
    missing = [name for name in joints if name not in known]
    if missing:
        raise RobotError(f"{path}: no joint {', '.join(map(repr, missing))} (joints: {', '.join(known)})")
    lock = [j for j in range(1, model.njoints) if model.names[j] not in joints]
    if not lock:
        return model
    return pin.buildReducedModel(model, lock, pin.neutral(model))


def _axes(model: pin.Model, ids: list[int], path: Path) -> list[np.ndarray]:
    """Unit rotation axis (3,) of each joint in its own frame; RobotError for non-revolute joints."""
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    out = []
    for j in ids:
        s = np.asarray(data.joints[j].S).reshape(6, -1)
        if s.shape[1] != 1 or np.linalg.norm(s[:3, 0]) > 1e-12 or np.linalg.norm(s[3:, 0]) < 1e-12:
            raise RobotError(f"{path}: joint {model.names[j]!r} is not a revolute joint "
                             f"({model.joints[j].shortname()})")
        out.append(s[3:, 0] / np.linalg.norm(s[3:, 0]))
    return out


def _canonical(model: pin.Model, path: Path, joints: tuple[str, ...], flange: str) -> pin.Model:
    """The reduced model rewritten as six revolute-Z joints (module docstring)."""
    if len(joints) != 6 or len(set(joints)) != 6:
        raise RobotError(f"{path}: [urdf] joints must name six different joints (A1..A6), got {list(joints)}")
    ids = [model.getJointId(name) for name in joints]
    for prev, j, name in zip([0, *ids[:-1]], ids, joints, strict=True):
        if model.parents[j] != prev:
            raise RobotError(f"{path}: joint {name!r} does not follow "
                             f"{'the root' if prev == 0 else repr(model.names[prev])}: the six joints "
                             "must form one serial chain in the order A1..A6")
    if not model.existFrame(flange):
        raise RobotError(f"{path}: no frame {flange!r} for the flange")
    fid = model.getFrameId(flange)
    if model.frames[fid].parentJoint != ids[5]:
        raise RobotError(f"{path}: flange frame {flange!r} does not move with {joints[5]!r}")
    axes = _axes(model, ids, path)
    turn = [pin.SE3(_z_to(a), np.zeros(3)) for a in axes]
    out = pin.Model()
    out.name = model.name
    parent, before = 0, pin.SE3.Identity()
    for j, q, name in zip(ids, turn, joints, strict=True):
        placement = before.inverse() * model.jointPlacements[j] * q
        parent = out.addJoint(parent, pin.JointModelRZ(), placement, name)
        inert = model.inertias[j]
        rot = q.rotation
        out.appendBodyToJoint(parent, pin.Inertia(inert.mass, rot.T @ inert.lever,
                                                  rot.T @ inert.inertia @ rot), pin.SE3.Identity())
        before = q
    out.addFrame(pin.Frame("flange", parent, 0, turn[5].inverse() * model.frames[fid].placement,
                           pin.FrameType.OP_FRAME))
    return out


@cache
def _load(path: str, joints: tuple[str, ...], flange: str, mtime_ns: int) -> UrdfArm:
    p = Path(path)
    model = _reduce(_read(p), p, joints)
    return UrdfArm(p, joints, flange, _canonical(model, p, joints, flange))


def load_urdf_arm(path: str | Path, joints, flange: str = "tool0") -> UrdfArm:
    """The six-joint arm of a URDF file (cached per path and modification time).

    ``joints``: the six URDF joint names for A1..A6; ``flange``: the URDF frame that is KUKA's
    flange (z out of the flange: ``tool0`` in ROS-Industrial URDFs, not their ``flange``).
    Raises :class:`RobotError` naming the file for anything it cannot use.
    """
    p = Path(path)
    try:
        mtime = p.stat().st_mtime_ns
    except OSError:
        raise RobotError(f"{p}: URDF file not found") from None
    return _load(str(p.resolve()), tuple(str(j) for j in joints), str(flange), mtime)


def urdf_flange_matrices(desc, axes_deg) -> np.ndarray:
    """Flange frames (..., 4, 4) [mm] from the URDF chain of a side file (``desc``: a
    :class:`.description.RobotDescription` with ``[urdf]``); axes (..., 6) [deg]."""
    if desc.urdf_path is None:
        raise RobotError(f"{desc.name}: the description has no [urdf] file")
    arm = load_urdf_arm(desc.urdf_path, desc.urdf_joints, desc.urdf_flange)
    placements = arm.placements_mm()
    theta = np.radians(desc.controller_to_dh(axes_deg))
    ct, st = np.cos(theta), np.sin(theta)
    out = np.broadcast_to(np.eye(4), theta.shape[:-1] + (4, 4)).copy()
    for i in range(6):
        rz = np.zeros(theta.shape[:-1] + (4, 4))
        c, s = ct[..., i], st[..., i]
        rz[..., 0, 0], rz[..., 0, 1], rz[..., 1, 0], rz[..., 1, 1] = c, -s, s, c
        rz[..., 2, 2] = rz[..., 3, 3] = 1.0
        out = out @ placements[i] @ rz
    return out @ arm.flange_mm()


def check_dh_against_urdf(desc, samples: int = 12, tol_mm: float = 1e-3) -> None:
    """Raise :class:`RobotError` when a side file's DH table and its URDF put the flange apart
    (position beyond ``tol_mm`` or orientation beyond 1e-6 rad at random axes in the ranges)."""
    axes = np.random.default_rng(0).uniform(desc.axis_min_deg, desc.axis_max_deg, (samples, 6))
    dh, urdf = dh_flange_matrices(desc, axes), urdf_flange_matrices(desc, axes)
    dist = np.linalg.norm(dh[:, :3, 3] - urdf[:, :3, 3], axis=1)
    turn = np.abs(dh[:, :3, :3] - urdf[:, :3, :3]).max(axis=(1, 2))
    worst = int(np.argmax(dist / tol_mm + turn / 1e-6))
    if dist[worst] > tol_mm or turn[worst] > 1e-6:
        raise RobotError(
            f"{desc.path}: the [kinematics] DH table and the URDF disagree: at {format_axes(axes[worst])} "
            f"the flanges are {dist[worst]:.3f} mm apart (rotation entries differ by {turn[worst]:.2g}); "
            "check the DH table and its sign/offset_deg against the URDF"
        )
