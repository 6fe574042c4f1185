"""Test helper: the vendor-published URDF as an independent kinematic reference.

Reads ``kroshu__kr210_r2700_2_macro.xacro`` from the reference folder, expands the few xacro
expressions it uses (``${prefix}``, ``${package_name}``, ``${radians(x)}``, ``${pi}``,
``${pi/2}``), builds the chain with Pinocchio and returns the ``flange`` frame for joint values
A1..A6 in radians (the URDF's joints are the controller's axes without sign flips or offsets).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

MACRO = "kroshu__kr210_r2700_2_macro.xacro"


def _expand(match: re.Match) -> str:
    expr = match.group(1).strip()
    if expr in ("prefix", "package_name"):
        return ""
    if expr == "pi":
        return repr(math.pi)
    if expr == "pi/2":
        return repr(math.pi / 2)
    radians = re.fullmatch(r"radians\(\s*([-+0-9.eE]+)\s*\)", expr)
    if radians:
        return repr(math.radians(float(radians.group(1))))
    raise ValueError(f"xacro expression not handled: ${{{expr}}}")


def expand_macro(text: str) -> str:
    """URDF text of the xacro macro's body (one robot, empty prefix)."""
    expanded = re.sub(r"\$\{([^}]*)\}", _expand, text)
    body = re.search(r"<xacro:macro[^>]*>(.*)</xacro:macro>", expanded, re.S)
    if body is None:
        raise ValueError("no <xacro:macro> in the reference file")
    return f'<?xml version="1.0"?>\n<robot name="reference">{body.group(1)}</robot>\n'


class UrdfArm:
    """Pinocchio model of the reference URDF; frames in metres."""

    def __init__(self, reference_dir: Path):
        import pinocchio as pin

        self._pin = pin
        self.model = pin.buildModelFromXML(expand_macro((Path(reference_dir) / MACRO).read_text()))
        self.data = self.model.createData()
        self.flange_id = self.model.getFrameId("flange")
        assert self.model.nq == 6

    def flange(self, q_rad) -> np.ndarray:
        """(4, 4) flange frame in ``base_link`` [m] for joint values (6,) [rad]."""
        self._pin.framesForwardKinematics(self.model, self.data, np.asarray(q_rad, dtype=float))
        return np.array(self.data.oMf[self.flange_id].homogeneous)


# The shipped robots/kr210-r2700-2.toml (at 1b35a08) turns A6 the wrong way round against this URDF
# and has no flange frame (the DH frame 6 has z out of the flange, the URDF/KUKA flange x).
# Until the data file is corrected, the kinematics tests run on a copy with this fix applied:
# (regex on a whole line of the TOML, replacement).
PROPOSED_FIX = (
    (r"^sign = \[.*\]$", "sign = [-1, 1, 1, 1, 1, -1]"),
    (r"^(a3_stretched_deg = .*)$", "\\1\nflange_abc_deg = [90.0, -90.0, 0.0]"),
)


def agrees_with_urdf(desc, arm: UrdfArm, samples: int = 20, seed: int = 7) -> bool:
    """Whether the description's flange frame equals the URDF's at random configurations."""
    from krlopt.robot.kinematics import flange_matrices

    axes = np.random.default_rng(seed).uniform(desc.axis_min_deg, desc.axis_max_deg, (samples, 6))
    ours = flange_matrices(desc, axes)
    ref = np.array([arm.flange(np.radians(a)) for a in axes])
    ref[:, :3, 3] *= 1000.0
    return bool(np.allclose(ours, ref, atol=1e-6))


def kinematic_description(arm: UrdfArm, tmp_dir: Path):
    """The shipped description if it agrees with the URDF, else a copy with PROPOSED_FIX."""
    from krlopt.robot.description import load_robot, resolve_robot_path

    shipped = load_robot()
    if agrees_with_urdf(shipped, arm):
        return shipped
    text = resolve_robot_path(None).read_text(encoding="utf-8")
    for pattern, replacement in PROPOSED_FIX:
        text = re.sub(pattern, replacement, text, count=1, flags=re.M)
    path = Path(tmp_dir) / "kr210-r2700-2-fixed.toml"
    path.write_text(text, encoding="utf-8")
    return load_robot(path)
