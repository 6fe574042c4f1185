"""After calibration, the controller variants (interface I1) still consistent with the recordings.

Each variant of the base description (``[[motion.variant]]``) is applied on top of the calibrated
``[motion]`` (as the overlay will apply it) and run on every recorded run, with the calibrated
time shifts. It stays when on every run its duration (departure to standstill) is within
max(0.03 s, 2 %) of the recording, beyond the calibrated model's own duration residual, and its
position residual is at most twice the calibrated model's plus 0.05 deg. The calibrated model
itself is the new ``default``.

A constant the recordings bound from below only (a share no recorded run is limited by, a cap
never reached) is written as the description's own estimate clipped to that bound; a variant
``open_<constant>`` carries its other end (the share 1.0, the cap none) and, where the value
written lies above the bound, ``bound_<constant>`` the bound, so the robust optimisation spans what
the recordings leave open. They are judged like the base's variants (they fit the recordings
alike by construction; the check says so).
"""

from __future__ import annotations

import dataclasses

from ..motion.controller import motion_parameters
from ..motion.variants import DEFAULT, motion_variants
from .fit import run_misfit

TIME_ABS_S, TIME_REL = 0.03, 0.02
RMS_FACTOR, RMS_EXTRA_DEG = 2.0, 0.05


def calibrated_description(desc, result):
    """``desc`` with the calibration's [motion] and [friction] applied (in memory)."""
    raw = dict(desc.raw)
    raw["motion"] = {**desc.raw.get("motion", {}), **result.motion}
    if result.friction is not None:
        raw["friction"] = {**desc.raw.get("friction", {}), **result.friction}
    return dataclasses.replace(desc, raw=raw)


def consistent_variants(desc, result) -> tuple[list[dict], list[dict]]:
    """(the ``[[motion.variant]]`` entries to write, a verdict per variant of the base)."""
    cal = calibrated_description(desc, result)
    entries = {e.get("name"): e for e in desc.raw.get("motion", {}).get("variant", []) if isinstance(e, dict)}
    kept = [{"name": DEFAULT, "source": "krlopt calibrate: fitted on " + ", ".join(result.sources)}]
    verdicts = []
    own = [(r.rms_deg, r.duration_model_s - r.duration_measured_s) for r in result.residuals]
    for variant in motion_variants(cal)[1:]:
        ok, verdict = _verdict(variant.name, motion_parameters(variant.desc), result, own)
        verdicts.append(verdict)
        if ok and variant.name in entries:
            kept.append(dict(entries[variant.name]))
    for entry in open_variants(cal, result):
        desc_v = dataclasses.replace(cal, raw={**cal.raw, "motion": {**cal.raw["motion"], **{
            k: v for k, v in entry.items() if k not in ("name", "source")}}})
        ok, verdict = _verdict(entry["name"], motion_parameters(desc_v), result, own)
        verdicts.append(verdict)
        if ok:
            kept.append(entry)
    return kept, verdicts


def _verdict(name, par, result, own) -> tuple[bool, dict]:
    """Whether a variant's parameters reproduce every recorded run within the calibrated
    model's own residuals (time and RMS, plus the allowances), and its verdict entry."""
    worst_rms, worst_dt, ok = 0.0, 0.0, True
    for case, shift, (rms0, dt0) in zip(result.cases, result.shifts, own, strict=True):
        rms, dt = run_misfit(par, case, shift)
        allowed = max(TIME_ABS_S, TIME_REL * case.measured_s) + abs(dt0)
        ok &= abs(dt) <= allowed and rms <= RMS_FACTOR * rms0 + RMS_EXTRA_DEG
        worst_rms, worst_dt = max(worst_rms, rms), max(worst_dt, abs(dt), key=abs)
    return ok, {"name": name, "verdict": "kept" if ok else "dropped",
                "rms_deg": worst_rms, "duration_error_s": worst_dt}


def open_variants(cal, result) -> list[dict]:
    """The ``[[motion.variant]]`` entries of the constants the recordings bound from one side only:
    ``open_<constant>`` at the other end of what fits them alike, and ``bound_<constant>`` at the
    bound where the value written (the description's) lies above it."""
    motion = cal.raw["motion"]
    out = []
    for name, key, axis, written, other, bound in result.open_constants:
        label = name.replace("acceleration_cap_deg_s2[", "cap_").replace("]", "")
        ends = [("open", other, "the other end of what fits them alike")]
        if bound < written * (1 - 1e-9):
            ends.insert(0, ("bound", bound, "the bound, the slow end of what fits them alike"))
        for prefix, end, what in ends:
            if axis is None:
                value = float(end)
            else:
                value = [float(v) for v in motion[key]]
                value[axis] = float(end)
            out.append({"name": f"{prefix}_{label}", "source": f"krlopt calibrate: {name} is not "
                        f"identified by the recordings (at least {bound:g}, written {written:g}, the "
                        f"description's estimate clipped to that bound); this variant runs {end:g}, {what}",
                        key: value})
    return out
