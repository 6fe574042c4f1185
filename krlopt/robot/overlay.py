"""Robot description overlays (interface I4): a TOML that names its base description and
overrides some of its tables, e.g. the constants ``krlopt calibrate`` fitted to one robot.

An overlay has an ``[overlay]`` table with ``base`` (a built-in robot name, or a .toml path
relative to the overlay) and any tables of a description. Each of its tables is merged into the
base's table of that name key by key (a key of the overlay replaces the base's key; a nested
table merges the same way; lists, including arrays of tables such as ``[[motion.variant]]``,
are replaced whole). Everything else comes from the base. ``name`` defaults to the overlay's
file name. The merged description keeps the overlay's ``[overlay]`` table (source files, date,
fit quality) for the reader; an overlay's base may itself be an overlay.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from ..errors import RobotError
from .paths import resolve_robot_path


def is_overlay(data: dict) -> bool:
    """Whether a description's TOML data is an overlay."""
    return isinstance(data.get("overlay"), dict)


def _merged(base: dict, top: dict) -> dict:
    out = dict(base)
    for key, value in top.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            out[key] = _merged(base[key], value)
        else:
            out[key] = value
    return out


def base_path(data: dict, path: Path) -> Path:
    """The base description's file of an overlay at ``path``."""
    base = data["overlay"].get("base")
    if not isinstance(base, str) or not base:
        raise RobotError(f"{path}: [overlay] base must name a robot description (a built-in name or a .toml)")
    relative = path.parent / base
    return resolve_robot_path(relative if relative.suffix.lower() == ".toml" else base)


def resolve_overlay(data: dict, path: Path, seen: tuple = ()) -> dict:
    """The full description data of the overlay ``data`` read from ``path``: its base's data with
    the overlay's tables merged in. Relative file names of the base (``[urdf] path``) are made
    absolute, so that they still point at the base's files."""
    base = base_path(data, path).resolve()
    if base in seen or base == path.resolve():
        raise RobotError(f"{path}: [overlay] base {data['overlay']['base']!r} leads back to itself")
    try:
        under = tomllib.loads(base.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise RobotError(f"{base}: cannot read the base description of {path}: {exc}") from None
    if is_overlay(under):
        under = resolve_overlay(under, base, seen + (path.resolve(),))
    if isinstance(under.get("urdf"), dict) and "path" in under["urdf"]:
        under["urdf"] = dict(under["urdf"], path=str((base.parent / under["urdf"]["path"]).resolve()))
    out = _merged(under, {k: v for k, v in data.items() if k != "overlay"})
    out.setdefault("name", path.stem)
    if "name" not in data:
        out["name"] = path.stem
    out["overlay"] = dict(data["overlay"], base_file=str(base))
    return out


def duration_residual_s(desc) -> float:
    """The largest amount [s] by which a calibrated description's model missed the duration of a
    run it was fitted to (``[[overlay.residual]]``, written by ``krlopt calibrate``); 0 for a
    description that is not a calibration. The optimiser takes it off a move's time allowance:
    a forecast is not trusted closer than the model met its own recording."""
    overlay = desc.raw.get("overlay") if isinstance(getattr(desc, "raw", None), dict) else None
    runs = overlay.get("residual") if isinstance(overlay, dict) else None
    misses = [abs(float(r["duration_model_s"]) - float(r["duration_measured_s"]))
              for r in runs or () if isinstance(r, dict)
              and isinstance(r.get("duration_model_s"), int | float)
              and isinstance(r.get("duration_measured_s"), int | float)]
    return max(misses, default=0.0)
