"""The robot's own limits' worst margins in one compiled pass (:func:`.limits.worst_margins`).

Each margin is the arithmetic of its limit's ``margin`` (:mod:`.limits`), sample by sample and
in the same order of operations, so the smallest one is the same float as ``np.min`` of the
numpy array (a NaN anywhere gives NaN, as ``np.min`` does): one call per candidate instead of
four limits' temporaries and reductions.
"""

from __future__ import annotations

import numpy as np
from numba import njit

AXIS_RANGE, SPEED, ACCELERATION, TORQUE = 0, 1, 2, 3  # the slots of standard_minima's flags


@njit(cache=True)
def _least(best, v):
    """min(best, v), NaN once either is NaN (np.min's rule)."""
    if v < best or v != v:
        return v
    return best


@njit(cache=True)
def standard_minima(q, qd, qdd, tau, speed_limit, lower, upper, acc, torque, rounded, flags):
    """The smallest margin (4,) of the axis range, speed, acceleration and torque limits of one
    evaluated motion (each (N, 6)); ``flags[k]`` 0: slot k not computed (left at +inf);
    ``rounded`` 1 + ROUNDING, as the limits compute it."""
    out = np.full(4, np.inf)
    n, m = q.shape
    for k in range(n):
        for i in range(m):
            if flags[AXIS_RANGE]:
                a = q[k, i] - lower[i]
                b = upper[i] - q[k, i]
                low = a if a < b or a != a else b  # np.minimum: NaN wins
                out[AXIS_RANGE] = _least(out[AXIS_RANGE], low / (upper[i] - lower[i]))
            if flags[SPEED]:
                s = speed_limit[k, i]
                s = s if not s < 1e-12 else 1e-12  # np.maximum(s, 1e-12), NaN kept
                out[SPEED] = _least(out[SPEED], rounded - abs(qd[k, i]) / s)
            if flags[ACCELERATION]:
                out[ACCELERATION] = _least(out[ACCELERATION], rounded - abs(qdd[k, i]) / acc[i])
            if flags[TORQUE]:
                out[TORQUE] = _least(out[TORQUE], 1.0 - abs(tau[k, i]) / torque[i])
    return out
