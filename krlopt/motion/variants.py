"""Controller variants: the executed-motion models the public facts leave open, as data.

A robot description's ``[[motion.variant]]`` entries each name one variant of the controller's
motion (``robots/README.md``, ``docs/motion-variants.md``)::

    [[motion.variant]]
    name = "wrist_capped"
    source = "study: wrist capped at [planning], +0.200 s for the via program"
    acceleration_cap_deg_s2 = [inf, inf, inf, 260.0, 260.0, 400.0]
    acc_torque_share = 0.4250        # its own k, calibrated on the measured original
    friction_scale = 1.0             # optional: [friction] scaled (Coulomb, static and viscous)

Every key other than ``name``, ``source`` and ``friction_scale`` overrides the ``[motion]`` key
of the same name. A variant's ``desc`` is the description with those applied (and its friction
scaled), so ``build_dynamics(variant.desc)`` and ``ControllerMotion()`` run it unchanged. The
first variant is always the nominal one, ``default``: the description itself.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..robot.description import RobotDescription
from .controller import MOTION_KEYS, MotionDataError, motion_parameters

DEFAULT = "default"
_OWN_KEYS = ("name", "source", "friction_scale", "member")
_FRICTION_SCALED = ("coulomb_nm", "viscous_nms", "static_nm")


@dataclass(frozen=True)
class ControllerVariant:
    """One controller variant: its name, where its structure and constants come from, and the
    robot description that runs it."""

    name: str
    source: str
    desc: RobotDescription = dataclasses.field(repr=False)
    # False: stored for studies and picked only by name (``--variants``), not in the set a via
    # point must hold on; its ``source`` says why (``member = false`` in the description)
    member: bool = True


# per description object (kept alive by the entry, so its id stays unique): the same variant
# descriptions each call, so build_dynamics' per-object cache builds each variant's model once
_CACHE: dict[int, tuple[RobotDescription, list[ControllerVariant]]] = {}


def motion_variants(desc: RobotDescription, names=None) -> list[ControllerVariant]:
    """The description's controller variants, ``default`` first; ``names`` (an iterable of
    names, a comma-separated text as ``--variants a,b`` gives it, or None for every member of the
    set) picks some, in the description's order, ``default`` always first. A variant stored with
    ``member = false`` comes only by name.

    Raises :class:`MotionDataError` (a ValueError) naming the file and the variant for a bad
    entry, and a ValueError listing the known names for an unknown one.
    """
    entry = _CACHE.get(id(desc))
    if entry is None or entry[0] is not desc:
        entry = _CACHE[id(desc)] = (desc, _build(desc))
    every = entry[1]
    if names is None:
        return [v for v in every if v.member]
    wanted = [str(n).strip() for n in (names.split(",") if isinstance(names, str) else names)]
    known = [v.name for v in every]
    unknown = [n for n in wanted if n not in known]
    if unknown:
        raise ValueError(f"{desc.path}: unknown controller variant(s) {', '.join(map(repr, unknown))} "
                         f"(known: {', '.join(known)})")
    return [v for v in every if v.name == DEFAULT or v.name in wanted]


def stored_variants(desc: RobotDescription) -> list[ControllerVariant]:
    """Every variant the description stores, members of the set or not, ``default`` first."""
    motion_variants(desc)
    return list(_CACHE[id(desc)][1])


def variant_names(desc: RobotDescription) -> list[str]:
    """The names of :func:`motion_variants` (the members of the set), ``default`` first."""
    return [v.name for v in motion_variants(desc)]


def _build(desc: RobotDescription) -> list[ControllerVariant]:
    motion = desc.raw.get("motion")
    entries = [] if not isinstance(motion, dict) else motion.get("variant", [])
    if not isinstance(entries, list) or not all(isinstance(e, dict) for e in entries):
        raise MotionDataError(f"{desc.path}: [motion] variant must be a list of [[motion.variant]] tables")
    out = [ControllerVariant(DEFAULT, "the description's own [motion] (nominal)", desc)]
    seen = {DEFAULT}
    for n, entry in enumerate(entries, 1):
        name = entry.get("name")
        where = f"{desc.path}: [[motion.variant]] {name!r}" if isinstance(name, str) and name \
            else f"{desc.path}: [[motion.variant]] number {n}"
        if not isinstance(name, str) or not name.strip() or name != name.strip() or "," in name:
            raise MotionDataError(f"{where}: needs a name (text without commas)")
        if name in seen and name != DEFAULT:
            raise MotionDataError(f"{where}: the name is used twice")
        unknown = sorted(set(entry) - set(MOTION_KEYS) - set(_OWN_KEYS))
        if unknown:
            raise MotionDataError(f"{where}: unknown key(s) {', '.join(unknown)} (a variant overrides "
                                  f"[motion] keys: {', '.join(MOTION_KEYS)}; and has name, source, "
                                  "friction_scale)")
        source = entry.get("source")
        if not isinstance(source, str) or not source.strip():
            raise MotionDataError(f"{where}: needs a source line (where its constants come from)")
        if name == DEFAULT:  # the nominal one may only be described, not changed
            if set(entry) - {"name", "source"}:
                raise MotionDataError(f"{where}: 'default' is the description's own [motion]; it takes "
                                      "only a source line")
            out[0] = ControllerVariant(DEFAULT, source, desc)
            continue
        member = entry.get("member", True)
        if not isinstance(member, bool):
            raise MotionDataError(f"{where}: member must be true or false, got {member!r}")
        seen.add(name)
        out.append(ControllerVariant(name, source, _variant_description(desc, entry, where), member))
    return out


def _variant_description(desc: RobotDescription, entry: dict, where: str) -> RobotDescription:
    overrides = {k: v for k, v in entry.items() if k not in _OWN_KEYS}
    motion = {k: v for k, v in desc.raw["motion"].items() if k != "variant"}
    raw = {**desc.raw, "motion": {**motion, **overrides}}
    scale = entry.get("friction_scale", 1.0)
    if isinstance(scale, bool) or not isinstance(scale, int | float) or not np.isfinite(scale) or scale < 0:
        raise MotionDataError(f"{where}: friction_scale must be a number >= 0, got {scale!r}")
    if scale != 1.0:
        fric = desc.raw.get("friction")
        if not fric:
            raise MotionDataError(f"{where}: friction_scale needs a [friction] table to scale")
        try:
            scaled = {k: [float(scale) * float(x) for x in fric[k]] for k in _FRICTION_SCALED if k in fric}
        except (TypeError, ValueError):
            raise MotionDataError(f"{where}: friction_scale: [friction] holds text") from None
        raw["friction"] = {**fric, **scaled,
                           "source": f"{fric.get('source', '')} x {float(scale):g} (variant {entry['name']})"}
    out = dataclasses.replace(desc, raw=raw)
    try:
        motion_parameters(out)
    except MotionDataError as exc:  # say which variant, keep the key the message names
        message = str(exc).removeprefix(f"{desc.path}: ")
        raise MotionDataError(f"{where}: {message}") from None
    return out
