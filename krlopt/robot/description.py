"""Robot descriptions as data: load a TOML file from ``robots/`` (or a user's path).

Everything numeric about a robot lives in its data file; this module only reads and checks
it into a frozen :class:`RobotDescription`. Angles stay in degrees here, as in the file.
``robots/README.md`` lists the keys of both kinds of description:

- a DH description (the built-in ``kr210-r2700-2.toml``): ``[kinematics]`` DH table, ``[mapping]``
  controller A_i -> DH theta_i, ``[limits]``, ``[planning]``, optional ``[gears]`` and
  ``[compensation]``, and at least one ``[inertia.NAME]`` data set;
- a URDF side file: ``[urdf] path = "arm.urdf"`` (relative to the TOML), ``joints = [six URDF
  joint names for A1..A6]``, ``flange = "tool0"`` (the URDF frame that is KUKA's flange,
  z out of the flange; default ``tool0``, ROS-Industrial's name for KUKA's ``$FLANGE``);
  ``[mapping]`` sign/offset_deg from the controller's A_i to the URDF joint value
  (q_i = sign_i * A_i + offset_i, deg); ``[limits]``, ``[planning]``, ``rated_payload_kg``,
  optional ``[compensation]``. The URDF's inertias are the data set ``urdf`` (the default);
  ``[inertia.NAME]`` sets given ``base-at-pose`` may be added. An optional ``[kinematics]`` DH
  table (with its own optional ``sign``/``offset_deg``: A_i -> DH theta_i, default the
  ``[mapping]``) gives closed-form inverse kinematics and Status; it is checked against the
  URDF's flange when loaded. Without it Cartesian points cannot be used (axis points can).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from fractions import Fraction
from functools import cache
from pathlib import Path

import numpy as np

from ..errors import RobotError
from .paths import DEFAULT_ROBOT, resolve_robot_path  # noqa: F401  (resolve_robot_path: public here too)

# The URDF frame that is KUKA's $FLANGE (z out of the flange) unless a side file names another:
# ROS-Industrial's `tool0` ("corresponds to the $FLANGE coordinate system in KUKA KRC controllers");
# its `flange` frame has x out of the flange (robots/README.md).
DEFAULT_URDF_FLANGE = "tool0"


@dataclass(frozen=True)
class InertialSet:
    """Masses, centres of mass and inertia tensors of the six moving links.

    ``frame`` says how ``com_mm``/``inertia_kgm2`` are given: ``base-at-pose`` (base-frame
    coordinates with the arm at ``pose_deg``) or ``link`` (each link's own DH frame).
    """

    name: str
    source: str
    frame: str
    mass_kg: np.ndarray  # (6,)
    com_mm: np.ndarray  # (6, 3)
    inertia_kgm2: np.ndarray  # (6, 6): xx, xy, xz, yy, yz, zz
    pose_deg: np.ndarray | None = None


@dataclass(frozen=True)
class RobotDescription:
    """One robot: kinematics (DH table and/or URDF), controller mapping, limits, inertial sets.

    The DH fields (``theta_offset_deg``, ``d_m``, ``a_m``, ``alpha_deg``, ``flange_abc_deg``,
    ``dh_sign``, ``dh_offset_deg``) are None for a URDF robot without a ``[kinematics]`` table;
    ``urdf_path`` is None for a DH robot. ``sign``/``offset_deg`` map controller axes to the
    dynamics model's joints (DH theta, or the URDF joint values).
    """

    name: str
    title: str
    path: Path
    rated_payload_kg: float
    theta_offset_deg: np.ndarray | None
    d_m: np.ndarray | None
    a_m: np.ndarray | None
    alpha_deg: np.ndarray | None
    opw_mm: dict
    a3_stretched_deg: float | None
    flange_abc_deg: np.ndarray | None  # KUKA flange frame ($FLANGE, z out) in DH frame 6 (A, B, C)
    sign: np.ndarray
    offset_deg: np.ndarray
    axis_min_deg: np.ndarray
    axis_max_deg: np.ndarray
    speed_deg_s: np.ndarray
    torque_nm: np.ndarray
    acceleration_deg_s2: np.ndarray | None
    planning_acceleration_deg_s2: np.ndarray
    gear_ratio: np.ndarray | None
    compensation_axis: int | None
    compensation_links: tuple[int, ...]
    inertia_sets: dict[str, InertialSet] = field(default_factory=dict)
    default_inertia: str = "cad"
    raw: dict = field(default_factory=dict, repr=False, compare=False)
    urdf_path: Path | None = None  # the URDF of a side file (absolute)
    urdf_joints: tuple[str, ...] = ()  # URDF joints for A1..A6
    urdf_flange: str | None = None  # URDF frame that is KUKA's flange
    dh_sign: np.ndarray | None = None  # controller A_i -> DH theta_i (default: sign)
    dh_offset_deg: np.ndarray | None = None  # (default: offset_deg)

    @property
    def has_dh(self) -> bool:
        """Whether a DH table is given (closed-form IK, Status)."""
        return self.d_m is not None

    def axes_to_dh_deg(self, axes_deg):
        """Full DH angles theta_i [deg] (theta offsets included) from controller axes A_i [deg]."""
        if not self.has_dh:
            raise RobotError(f"{self.name}: the description has no [kinematics] DH table")
        sign = self.sign if self.dh_sign is None else self.dh_sign
        offset = self.offset_deg if self.dh_offset_deg is None else self.dh_offset_deg
        return np.asarray(axes_deg, dtype=float) * sign + offset + self.theta_offset_deg

    def dh_deg_to_axes(self, theta_deg):
        """Controller axes [deg] from full DH angles [deg] (inverse of :meth:`axes_to_dh_deg`)."""
        if not self.has_dh:
            raise RobotError(f"{self.name}: the description has no [kinematics] DH table")
        sign = self.sign if self.dh_sign is None else self.dh_sign
        offset = self.offset_deg if self.dh_offset_deg is None else self.dh_offset_deg
        return (np.asarray(theta_deg, dtype=float) - self.theta_offset_deg - offset) / sign

    def inertia(self, name: str | None = None) -> InertialSet:
        key = name or self.default_inertia
        try:
            return self.inertia_sets[key]
        except KeyError:
            known = ", ".join(sorted(self.inertia_sets))
            raise RobotError(f"{self.name}: no inertial set {key!r} (known: {known})") from None

    def controller_to_dh(self, axes_deg):
        """Model joint variables sign_i * A_i + offset_i (deg) from controller axes A_i: the DH
        variables of a DH robot (the full DH angle is this plus ``theta_offset_deg``, zero for the
        built-in robot), the URDF joint values of a URDF robot."""
        return np.asarray(axes_deg, dtype=float) * self.sign + self.offset_deg

    def check_axes(self, axes_deg, what: str = "axis values") -> None:
        """Raise :class:`AxisRangeError` naming each axis outside the software limits."""
        from ..errors import AxisRangeError

        axes = np.asarray(axes_deg, dtype=float)
        if not np.all(np.isfinite(axes)):
            raise AxisRangeError(f"{what}: non-finite value in {axes.tolist()}")
        bad = [
            f"A{i + 1} {axes[i]:.3f} outside [{self.axis_min_deg[i]:g}, {self.axis_max_deg[i]:g}]"
            for i in range(6)
            if not (self.axis_min_deg[i] - 1e-9 <= axes[i] <= self.axis_max_deg[i] + 1e-9)
        ]
        if bad:
            raise AxisRangeError(f"{what}: " + "; ".join(bad))


def _vec(table: dict, key: str, path: Path, n: int = 6) -> np.ndarray:
    try:
        value = np.asarray(table[key], dtype=float)
    except KeyError:
        raise RobotError(f"{path}: missing key {key!r}") from None
    except (TypeError, ValueError):
        raise RobotError(f"{path}: {key!r} must be a list of numbers") from None
    if value.shape[:1] != (n,) or not np.all(np.isfinite(value)):
        raise RobotError(f"{path}: {key!r} must hold {n} finite numbers")
    return value


def _inertial_set(name: str, table: dict, path: Path) -> InertialSet:
    pose = table.get("pose_deg")
    return InertialSet(
        name=name,
        source=str(table.get("source", "")),
        frame=str(table.get("frame", "base-at-pose")),
        mass_kg=_vec(table, "mass_kg", path),
        com_mm=_vec(table, "com_mm", path).reshape(6, 3),
        inertia_kgm2=_vec(table, "inertia_kgm2", path).reshape(6, 6),
        pose_deg=None if pose is None else np.asarray(pose, dtype=float),
    )


def _dh_fields(kin: dict, mapping: dict, path: Path) -> dict:
    """The DH fields of a ``[kinematics]`` table (all None when there is none)."""
    if not kin:
        return dict(theta_offset_deg=None, d_m=None, a_m=None, alpha_deg=None, opw_mm={},
                    a3_stretched_deg=None, flange_abc_deg=None, dh_sign=None, dh_offset_deg=None)
    fields = dict(
        theta_offset_deg=_vec(kin, "theta_offset_deg", path) if "theta_offset_deg" in kin else np.zeros(6),
        d_m=_vec(kin, "d_m", path),
        a_m=_vec(kin, "a_m", path),
        alpha_deg=_vec(kin, "alpha_deg", path),
        opw_mm=dict(kin.get("opw_mm", {})),
        flange_abc_deg=_vec(kin, "flange_abc_deg", path, 3) if "flange_abc_deg" in kin else np.zeros(3),
        dh_sign=_vec(kin if "sign" in kin else mapping, "sign", path),
        dh_offset_deg=_vec(kin if "offset_deg" in kin else mapping, "offset_deg", path),
    )
    fields["a3_stretched_deg"] = _a3_stretched(fields, kin.get("a3_stretched_deg"), path)
    return fields


def _a3_stretched(dh: dict, given, path: Path) -> float:
    """A3 [deg] of the stretched arm, from the DH table: the wrist centre (DH frame 4) on the
    line through joints 2 and 3, i.e. theta3 = -atan2(-sin(alpha3) d4, a3), the angle where the
    IK's two elbows meet. A ``a3_stretched_deg`` in the file (rounded, for the reader) must agree
    to 1e-3 deg; the exact value is used, so Status bit 1 flips where the elbows do."""
    d4, a3, alpha3 = dh["d_m"][3], dh["a_m"][2], np.radians(dh["alpha_deg"][2])
    theta3 = -np.degrees(np.arctan2(-np.sin(alpha3) * d4, a3))
    axis = (theta3 - dh["theta_offset_deg"][2] - dh["dh_offset_deg"][2]) / dh["dh_sign"][2]
    value = float(np.mod(axis + 180.0, 360.0) - 180.0)
    if given is not None:
        try:
            stated = float(given)
        except (TypeError, ValueError):
            raise RobotError(f"{path}: 'a3_stretched_deg' must be a number") from None
        if abs(stated - value) > 1e-3:
            raise RobotError(f"{path}: a3_stretched_deg = {stated:g}, but the DH table puts the "
                             f"stretched arm (wrist centre on the A2-A3 line) at A3 {value:.4f}")
    return value


def _urdf_fields(table: dict, path: Path) -> dict:
    """``urdf_path``/``urdf_joints``/``urdf_flange`` and the URDF's own inertial set."""
    from .urdf import load_urdf_arm

    if "path" not in table or "joints" not in table:
        raise RobotError(f"{path}: [urdf] needs path = \"ARM.urdf\" and joints = [six joint names]")
    joints = table["joints"]
    if not isinstance(joints, list) or len(joints) != 6 or not all(isinstance(j, str) for j in joints):
        raise RobotError(f"{path}: [urdf] joints must be six joint names (A1..A6)")
    urdf = (path.parent / str(table["path"])).resolve()
    flange = str(table.get("flange", DEFAULT_URDF_FLANGE))
    arm = load_urdf_arm(urdf, joints, flange)
    mass, com, inertia = arm.inertials()
    urdf_set = InertialSet("urdf", f"{urdf.name} (link inertias of the URDF)", "urdf", mass, com, inertia)
    return dict(urdf_path=urdf, urdf_joints=tuple(joints), urdf_flange=flange), urdf_set


def _compensation(comp: dict, path: Path) -> tuple[int | None, tuple[int, ...]]:
    """``[compensation] axis`` and ``links``: one axis 1..6 and the links (axis..6) it carries."""
    if not comp:
        return None, ()
    axis, links = comp.get("axis"), comp.get("links")

    def whole(v) -> bool:
        return isinstance(v, int) and not isinstance(v, bool)

    if not whole(axis) or not 1 <= axis <= 6:
        raise RobotError(f"{path}: [compensation] axis must be one axis number 1..6, got {axis!r}")
    if (not isinstance(links, list) or not links or not all(whole(i) for i in links)
            or len(set(links)) != len(links) or not all(axis <= i <= 6 for i in links)):
        raise RobotError(f"{path}: [compensation] links must list different links {axis}..6 (those "
                         f"whose weight axis {axis} carries), got {links!r}")
    return axis, tuple(links)


@cache
def load_robot(name_or_path: str | Path | None = None) -> RobotDescription:
    """Load and check a robot description (cached per name or path)."""
    path = resolve_robot_path(name_or_path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise RobotError(f"{path}: cannot read robot description: {exc}") from None
    if "overlay" in data:  # a calibrated overlay on a base description (krlopt/robot/overlay.py)
        from .overlay import resolve_overlay

        data = resolve_overlay(data, path)
    kin = data.get("kinematics", {})
    lim = data.get("limits", {})
    mapping = data.get("mapping", {})
    plan = data.get("planning", {})
    gears = data.get("gears", {})
    comp_axis, comp_links = _compensation(data.get("compensation", {}), path)
    acc = lim.get("acceleration_deg_s2")
    ratio = gears.get("ratio")
    sets = {k: _inertial_set(k, v, path) for k, v in data.get("inertia", {}).items()}
    urdf: dict = {}
    if "urdf" in data:
        urdf, urdf_set = _urdf_fields(data["urdf"], path)
        sets = {"urdf": urdf_set, **sets}
    elif not kin:
        raise RobotError(f"{path}: neither a [kinematics] DH table nor a [urdf] file")
    if not sets:
        raise RobotError(f"{path}: no [inertia.*] data set")
    desc = RobotDescription(
        name=str(data.get("name", path.stem)),
        title=str(data.get("title", data.get("name", path.stem))),
        path=path,
        rated_payload_kg=float(data.get("rated_payload_kg", 0.0)),
        sign=_vec(mapping, "sign", path),
        offset_deg=_vec(mapping, "offset_deg", path),
        axis_min_deg=_vec(lim, "axis_min_deg", path),
        axis_max_deg=_vec(lim, "axis_max_deg", path),
        speed_deg_s=_vec(lim, "speed_deg_s", path),
        torque_nm=_vec(lim, "torque_nm", path),
        acceleration_deg_s2=None if acc is None else _vec(lim, "acceleration_deg_s2", path),
        planning_acceleration_deg_s2=_vec(plan, "acceleration_deg_s2", path),
        gear_ratio=None if ratio is None else np.array([float(Fraction(r)) for r in ratio]),
        compensation_axis=comp_axis,
        compensation_links=comp_links,
        inertia_sets=sets,
        default_inertia=str(data.get("default_inertia", next(iter(sets)))),
        raw=data,
        **_dh_fields(kin, mapping, path),
        **urdf,
    )
    if np.any(desc.axis_min_deg >= desc.axis_max_deg):
        raise RobotError(f"{path}: axis_min_deg must be below axis_max_deg")
    if not np.all(np.isin(desc.sign, (-1.0, 1.0))):
        raise RobotError(f"{path}: [mapping] sign must hold six values -1 or 1")
    if desc.default_inertia not in sets:
        raise RobotError(f"{path}: default_inertia {desc.default_inertia!r} is not a data set "
                         f"(known: {', '.join(sets)})")
    if desc.urdf_path is not None and desc.has_dh:
        from .urdf import check_dh_against_urdf

        check_dh_against_urdf(desc)
    return desc
