"""Where a robot description is: a built-in name or a TOML file (used by the description
reader and by overlays, which name their base the same way)."""

from __future__ import annotations

from pathlib import Path

from ..errors import RobotError
from ..resources import robot_dir

DEFAULT_ROBOT = "kr210-r2700-2"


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
