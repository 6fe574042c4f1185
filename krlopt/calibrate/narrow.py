"""After calibration, the controller variants (interface I1) still consistent with the recordings.

Each variant of the base description (``[[motion.variant]]``) is applied on top of the calibrated
``[motion]`` (as the overlay will apply it) and run on every recorded run, with the calibrated
time shifts. It stays when on every run its duration (departure to standstill) is within
max(0.03 s, 2 %) of the recording, beyond the calibrated model's own duration residual, and its
position residual is at most twice the calibrated model's plus 0.05 deg. The calibrated model
itself is the new ``default``.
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
        par = motion_parameters(variant.desc)
        worst_rms, worst_dt, ok = 0.0, 0.0, True
        for case, shift, (rms0, dt0) in zip(result.cases, result.shifts, own, strict=True):
            rms, dt = run_misfit(par, case, shift)
            allowed = max(TIME_ABS_S, TIME_REL * case.measured_s) + abs(dt0)
            ok &= abs(dt) <= allowed and rms <= RMS_FACTOR * rms0 + RMS_EXTRA_DEG
            worst_rms, worst_dt = max(worst_rms, rms), max(worst_dt, abs(dt), key=abs)
        verdicts.append({"name": variant.name, "verdict": "kept" if ok else "dropped",
                         "rms_deg": worst_rms, "duration_error_s": worst_dt})
        if ok and variant.name in entries:
            kept.append(dict(entries[variant.name]))
    return kept, verdicts
