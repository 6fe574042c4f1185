"""``$config.dat``: TOOL_DATA[n] and BASE_DATA[n] frames, LOAD_DATA[n] payloads, their names."""

from __future__ import annotations

from pathlib import Path

from .model import Aggregate, ControllerConfig, Frame, Load
from .parse import parse_dat


def frame_of(agg: Aggregate) -> Frame:
    """A FRAME aggregate ``{X ..,Y ..,Z ..,A ..,B ..,C ..}`` (mm, deg); missing fields are 0."""
    return Frame(*(agg.number(k) or 0.0 for k in ("X", "Y", "Z", "A", "B", "C")))


def load_config(path, encoding: str | None = None) -> ControllerConfig:
    """Tools, bases, loads (and TOOL_NAME/BASE_NAME) of a ``$config.dat``, by index."""
    dat = parse_dat(path, encoding)
    config = ControllerConfig(path=Path(path))
    for decl in dat.declarations:
        if not decl.index or len(decl.index) < 1:
            continue
        n, key, value = decl.index[0], decl.name.upper(), decl.value
        if key == "TOOL_DATA" and isinstance(value, Aggregate):
            config.tools[n] = frame_of(value)
        elif key == "BASE_DATA" and isinstance(value, Aggregate):
            config.bases[n] = frame_of(value)
        elif key == "LOAD_DATA" and isinstance(value, Aggregate):
            cm = value.get("CM")
            j = value.get("J")
            inertia = (0.0, 0.0, 0.0)
            if isinstance(j, Aggregate):
                inertia = tuple(j.number(k) or 0.0 for k in "XYZ")
            config.loads[n] = Load(value.number("M") if value.number("M") is not None else -1.0,
                                   frame_of(cm) if isinstance(cm, Aggregate) else Frame(), inertia)
        elif key == "TOOL_NAME" and isinstance(value, str):
            config.tool_names[n] = value.strip()
        elif key == "BASE_NAME" and isinstance(value, str):
            config.base_names[n] = value.strip()
    return config
