"""The calibration as a robot description overlay (interface I4, :mod:`krlopt.robot.overlay`).

``[overlay]`` names the base description and records the source files, the date, the fit
quality, every constant with its standard deviation and the residuals per run; ``[motion]`` and
``[friction]`` hold the fitted values (merged over the base's tables key by key), and
``[motion] variant`` the controller variants still consistent with the recording.
"""

from __future__ import annotations

import datetime as _dt
import math
import os
from pathlib import Path


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        if math.isnan(v):
            return "nan"
        return repr(round(v, 6))
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    if v is None:
        raise ValueError("TOML has no null")
    return _value(float(v))


def _key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() else _value(k)


def toml_table(name: str, table: dict) -> list[str]:
    """``[name]`` with scalar keys inline, sub-tables as ``[name.sub]``, lists of tables as
    ``[[name.sub]]`` (None values left out)."""
    head, subs = [f"[{name}]"], []
    for k, v in table.items():
        if v is None:
            continue
        if isinstance(v, dict):
            subs += [""] + toml_table(f"{name}.{_key(k)}", v)
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for item in v:
                subs += ["", f"[[{name}.{_key(k)}]]"] + [f"{_key(a)} = {_value(b)}" for a, b in item.items()
                                                         if b is not None]
        else:
            head.append(f"{_key(k)} = {_value(v)}")
    return head + subs


def base_reference(robot, out_path) -> str:
    """How the overlay names its base: a built-in name as given, a file relative to the overlay."""
    from ..robot.description import DEFAULT_ROBOT

    robot = robot or DEFAULT_ROBOT
    if Path(str(robot)).suffix.lower() != ".toml" and not Path(str(robot)).exists():
        return str(robot)
    return os.path.relpath(Path(robot).resolve(), Path(out_path).resolve().parent).replace(os.sep, "/")


def overlay_text(result, robot, out_path, programs, variants=None, date=None) -> str:
    """The overlay TOML of a :class:`~krlopt.calibrate.fit.CalibrationResult`."""
    date = date or _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    constants = [{"name": c.name, "value": c.value if c.unit or c.sigma is not None else None,
                  "sigma": c.sigma if c.sigma is not None and math.isfinite(c.sigma) else None,
                  "unit": c.unit or None, "note": c.note or None} for c in result.constants]
    residuals = [{"run": r.label, "recording": r.recording, "rms_deg": round(r.rms_deg, 4),
                  "max_deg": round(r.max_deg, 4), "rms_speed_deg_s": round(r.rms_speed_deg_s, 3),
                  "duration_measured_s": round(r.duration_measured_s, 4),
                  "duration_model_s": round(r.duration_model_s, 4),
                  "torque_rms_nm": [(-1.0 if v is None else v) for v in r.torque_rms_nm]
                  if r.torque_rms_nm else None} for r in result.residuals]
    overlay = {
        "base": base_reference(robot, out_path),
        "made_by": "krlopt calibrate",
        "date": date,
        "recordings": list(result.sources),
        "programs": [str(p) for p in programs],
        "fit_rms_deg": round(result.rms_deg, 4),
        "fit_samples": result.samples,
        "structure_costs": {k: round(v, 3) for k, v in result.alternatives.items()},
        "constant": constants,
        "residual": residuals,
    }
    motion = dict(result.motion)
    if variants is not None:
        motion["variant"] = variants
    lines = ["# Robot description OVERLAY written by `krlopt calibrate` (docs/calibration.md).",
             "# Its tables are merged over the base description's; --robot accepts this file everywhere.",
             ""]
    lines += toml_table("overlay", overlay) + [""] + toml_table("motion", motion)
    if result.friction is not None:
        lines += ["", "# joint friction fitted on the recorded torques (Coulomb, viscous; no Stribeck term)"]
        lines += toml_table("friction", dict(result.friction, source=f"krlopt calibrate {date}"))
    return "\n".join(lines) + "\n"
