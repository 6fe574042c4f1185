"""Robot descriptions as data: load a TOML file from ``robots/`` (or a user's path).

Everything numeric about a robot lives in its data file; this module only reads and checks
it into a frozen :class:`RobotDescription`. Angles stay in degrees here, as in the file.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from fractions import Fraction
from functools import cache
from pathlib import Path

import numpy as np

from ..errors import RobotError
from ..resources import robot_dir

DEFAULT_ROBOT = "kr210-r2700-2"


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
    name: str
    title: str
    path: Path
    rated_payload_kg: float
    theta_offset_deg: np.ndarray
    d_m: np.ndarray
    a_m: np.ndarray
    alpha_deg: np.ndarray
    opw_mm: dict
    a3_stretched_deg: float
    flange_abc_deg: np.ndarray  # KUKA flange frame in DH frame 6 (A, B, C)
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

    def inertia(self, name: str | None = None) -> InertialSet:
        key = name or self.default_inertia
        try:
            return self.inertia_sets[key]
        except KeyError:
            known = ", ".join(sorted(self.inertia_sets))
            raise RobotError(f"{self.name}: no inertial set {key!r} (known: {known})") from None

    def controller_to_dh(self, axes_deg):
        """DH joint variables sign_i * A_i + offset_i (deg) from controller axes A_i (the full DH
        angle is this plus ``theta_offset_deg``, zero for the built-in robot)."""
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


def resolve_robot_path(name_or_path: str | Path | None) -> Path:
    """A built-in robot name (``kr210-r2700-2``) or a path to a TOML description."""
    if name_or_path is None:
        name_or_path = DEFAULT_ROBOT
    candidate = Path(name_or_path)
    if candidate.suffix.lower() == ".toml" or candidate.exists():
        if not candidate.is_file():
            raise RobotError(f"{candidate}: robot description not found")
        return candidate
    builtin = robot_dir() / f"{name_or_path}.toml"
    if builtin.is_file():
        return builtin
    known = ", ".join(sorted(p.stem for p in robot_dir().glob("*.toml")))
    raise RobotError(f"unknown robot {str(name_or_path)!r} (built in: {known}; or give a .toml file)")


@cache
def load_robot(name_or_path: str | Path | None = None) -> RobotDescription:
    """Load and check a robot description (cached per name or path)."""
    path = resolve_robot_path(name_or_path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise RobotError(f"{path}: cannot read robot description: {exc}") from None
    kin = data.get("kinematics", {})
    lim = data.get("limits", {})
    mapping = data.get("mapping", {})
    plan = data.get("planning", {})
    gears = data.get("gears", {})
    comp = data.get("compensation", {})
    acc = lim.get("acceleration_deg_s2")
    ratio = gears.get("ratio")
    sets = {k: _inertial_set(k, v, path) for k, v in data.get("inertia", {}).items()}
    if not sets:
        raise RobotError(f"{path}: no [inertia.*] data set")
    desc = RobotDescription(
        name=str(data.get("name", path.stem)),
        title=str(data.get("title", data.get("name", path.stem))),
        path=path,
        rated_payload_kg=float(data.get("rated_payload_kg", 0.0)),
        theta_offset_deg=_vec(kin, "theta_offset_deg", path),
        d_m=_vec(kin, "d_m", path),
        a_m=_vec(kin, "a_m", path),
        alpha_deg=_vec(kin, "alpha_deg", path),
        opw_mm=dict(kin.get("opw_mm", {})),
        a3_stretched_deg=float(kin.get("a3_stretched_deg", 0.0)),
        flange_abc_deg=np.asarray(kin.get("flange_abc_deg", (0.0, 0.0, 0.0)), dtype=float),
        sign=_vec(mapping, "sign", path),
        offset_deg=_vec(mapping, "offset_deg", path),
        axis_min_deg=_vec(lim, "axis_min_deg", path),
        axis_max_deg=_vec(lim, "axis_max_deg", path),
        speed_deg_s=_vec(lim, "speed_deg_s", path),
        torque_nm=_vec(lim, "torque_nm", path),
        acceleration_deg_s2=None if acc is None else _vec(lim, "acceleration_deg_s2", path),
        planning_acceleration_deg_s2=_vec(plan, "acceleration_deg_s2", path),
        gear_ratio=None if ratio is None else np.array([float(Fraction(r)) for r in ratio]),
        compensation_axis=comp.get("axis"),
        compensation_links=tuple(comp.get("links", ())),
        inertia_sets=sets,
        default_inertia=str(data.get("default_inertia", next(iter(sets)))),
        raw=data,
    )
    if np.any(desc.axis_min_deg >= desc.axis_max_deg):
        raise RobotError(f"{path}: axis_min_deg must be below axis_max_deg")
    return desc
