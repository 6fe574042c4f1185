"""Compiled kernels of the controller's motion (:mod:`.controller`): piecewise constant-jerk
setpoints, their moving average, the DH chain's TCP positions, and the superposed run.

The setpoints of one PTP are pieces (6, P) per axis: start times, jerk, position, speed and
acceleration at each start, and the integral of the position from 0 to each start. The
superposed run (:func:`superposed_sources`, :func:`superposed_samples`) is the blend model
``"superpose"`` of :meth:`.controller.ControllerMotion._superposed` and its sampling in two
compiled passes: the same arithmetic in the same order as the numpy path it replaces (bit for
bit, ``tests/motion/test_compiled_run.py``), without its ~40 small numpy calls per run.
"""

from __future__ import annotations

import numpy as np
from numba import njit

PIECES = 9  # per ruckig plan and axis: 2 brake pieces + 7 constant-jerk phases
SWITCH_POINTS = 24  # samples of the second half of a motion searched for the blend start
CDIS, CPTP, CVEL = 0, 1, 2  # approximation modes, as superposed_sources reads them
DEG_TO_RAD = np.pi / 180.0  # what np.radians multiplies by


@njit(cache=True)
def _piece(s, n, i, k, x):
    """The index of the piece of axis i that holds time x, searched on from piece k (x sorted)."""
    while k + 1 < n and s[i, k + 1] <= x:
        k += 1
    return k


@njit(cache=True)
def _at(s, j, p, v, a, cum, i, k, x):
    """Integral, position, speed and acceleration of axis i at time x in its piece k."""
    d = x - s[i, k]
    jj, p0, v0, a0 = j[i, k], p[i, k], v[i, k], a[i, k]
    return (cum[i, k] + d * (p0 + d * (v0 / 2 + d * (a0 / 6 + d * jj / 24))),
            p0 + d * (v0 + d * (a0 / 2 + d * jj / 6)),
            v0 + d * (a0 + d * jj / 2),
            a0 + d * jj)


@njit(cache=True)
def _raw_kernel(s, j, p, v, a, cum, t, out):
    """Setpoints at sorted times t (M,): out (4, M, 6) = position, speed, acceleration, integral."""
    n = s.shape[1]
    for i in range(6):
        k = 0
        for r in range(t.shape[0]):
            k = _piece(s, n, i, k, t[r])
            out[3, r, i], out[0, r, i], out[1, r, i], out[2, r, i] = _at(s, j, p, v, a, cum, i, k, t[r])


@njit(cache=True)
def _filtered_kernel(s, j, p, v, a, cum, t, filt, start, out):
    """The moving average over ``filt`` [s] of the setpoints at sorted times t (M,).

    q_f = (P(t) - P(t - T)) / T, q_f' = (q(t) - q(t - T)) / T, q_f'' = (q'(t) - q'(t - T)) / T
    with P the integral of q from 0; before 0 the axes rest at ``start``. out (3, M, 6).
    """
    n = s.shape[1]
    for i in range(6):
        k1 = 0
        k0 = 0
        for r in range(t.shape[0]):
            x = t[r]
            k1 = _piece(s, n, i, k1, x)
            big1, q1, w1, _ = _at(s, j, p, v, a, cum, i, k1, x)
            y = x - filt
            if y < 0.0:
                big0, q0, w0 = start[i] * y, start[i], 0.0
            else:
                k0 = _piece(s, n, i, k0, y)
                big0, q0, w0, _ = _at(s, j, p, v, a, cum, i, k0, y)
            out[0, r, i] = (big1 - big0) / filt
            out[1, r, i] = (q1 - q0) / filt
            out[2, r, i] = (w1 - w0) / filt


@njit(cache=True)
def _integrals_kernel(s, j, p, v, a, cum):
    """cum[i, k]: the integral of axis i's position from 0 to the start of its piece k (the
    pieces' exact integrals summed in order; pow as numpy's power computes it)."""
    for i in range(s.shape[0]):
        total = 0.0
        cum[i, 0] = 0.0
        for k in range(s.shape[1] - 1):
            d = s[i, k + 1] - s[i, k]
            total += (p[i, k] * d + v[i, k] * (d * d) / 2 + a[i, k] * d ** 3.0 / 6
                      + j[i, k] * d ** 4.0 / 24)
            cum[i, k + 1] = total




@njit(cache=True)
def _dh_positions_kernel(theta, d_mm, a_mm, ca, sa, end, out):
    """out[k] = (A_1(theta_k1) ... A_6(theta_k6) end)[:3, 3], A_i the DH link transforms."""
    m = np.empty((3, 4))
    nxt = np.empty((3, 4))
    link = np.zeros((4, 4))
    link[3, 3] = 1.0
    for k in range(theta.shape[0]):
        m[:, :] = 0.0
        m[0, 0] = m[1, 1] = m[2, 2] = 1.0
        for i in range(6):
            ct, st = np.cos(theta[k, i]), np.sin(theta[k, i])
            link[0, 0], link[0, 1], link[0, 2], link[0, 3] = ct, -st * ca[i], st * sa[i], a_mm[i] * ct
            link[1, 0], link[1, 1], link[1, 2], link[1, 3] = st, ct * ca[i], -ct * sa[i], a_mm[i] * st
            link[2, 1], link[2, 2], link[2, 3] = sa[i], ca[i], d_mm[i]
            for r in range(3):
                for c in range(4):
                    acc = 0.0
                    for j in range(4):
                        acc += m[r, j] * link[j, c]
                    nxt[r, c] = acc
            m[:, :] = nxt
        for r in range(3):
            acc = 0.0
            for j in range(4):
                acc += m[r, j] * end[j, 3]
            out[k, r] = acc




@njit(cache=True)
def _pieces_into(path, dur, moving, q0, target, t0, lead, s, j, p, v, a, cum):
    """One PTP's pieces from its path (5, 9) (start times, then jerk, position, speed and
    acceleration of the path parameter) into s..a (6, 10 + lead): with ``lead`` a rest at ``q0``
    from 0 and every start time shifted by ``t0`` first, a rest at ``target`` from ``dur`` on
    last; ``cum`` their integrals. A motion that does not move holds ``q0`` in its pieces."""
    o = 1 if lead else 0
    last = PIECES + o
    for i in range(6):
        d = target[i] - q0[i]
        if lead:
            s[i, 0], j[i, 0], p[i, 0], v[i, 0], a[i, 0] = 0.0, 0.0, q0[i], 0.0, 0.0
        for k in range(PIECES):
            s[i, k + o] = path[0, k] + t0 if lead else path[0, k]
            if moving:
                j[i, k + o], p[i, k + o] = d * path[1, k], q0[i] + d * path[2, k]
                v[i, k + o], a[i, k + o] = d * path[3, k], d * path[4, k]
            else:
                j[i, k + o], p[i, k + o], v[i, k + o], a[i, k + o] = 0.0, q0[i], 0.0, 0.0
        s[i, last] = dur + t0 if lead else dur
        j[i, last], p[i, last], v[i, last], a[i, last] = 0.0, target[i], 0.0, 0.0
    _integrals_kernel(s, j, p, v, a, cum)


@njit(cache=True)
def _switch(s, j, p, v, a, cum, dur, target, half, step, mode, value, vel_percent, speed, apo, chain, end):
    """:meth:`.controller.ControllerMotion._switch_time` on one PTP's own pieces (no lead)."""
    earliest = half * dur
    npts = min(max(int(np.ceil((dur - earliest) / step)), 1), SWITCH_POINTS) + 1
    grid = np.empty(npts)
    delta = dur - earliest
    div = npts - 1
    inc = delta / div
    for r in range(npts):
        grid[r] = (r / div * delta if inc == 0.0 else r * inc) + earliest
    grid[npts - 1] = dur
    q = np.empty((npts, 6))
    qd = np.empty((npts, 6))
    n = s.shape[1]
    for i in range(6):
        k = 0
        for r in range(npts):
            k = _piece(s, n, i, k, grid[r])
            _, q[r, i], qd[r, i], _ = _at(s, j, p, v, a, cum, i, k, grid[r])
    lead, top = 0, -1.0
    for i in range(6):
        x = np.abs(target[i] - q[0, i]) / speed[i]
        if x > top:
            lead, top = i, x
    dist = np.empty(npts)
    if mode == CDIS:
        theta = np.empty((npts + 1, 6))
        for r in range(npts + 1):
            for i in range(6):
                x = q[r, i] if r < npts else target[i]
                theta[r, i] = (x * chain[0, i] + chain[1, i] + chain[2, i]) * DEG_TO_RAD
        pos = np.empty((npts + 1, 3))
        _dh_positions_kernel(theta, chain[3], chain[4], chain[5], chain[6], end, pos)
        for r in range(npts):
            dx, dy, dz = pos[r, 0] - pos[npts, 0], pos[r, 1] - pos[npts, 1], pos[r, 2] - pos[npts, 2]
            dist[r] = np.sqrt(dx * dx + dy * dy + dz * dz)
        thr = value
    elif mode == CPTP:
        for r in range(npts):
            dist[r] = np.abs(q[r, lead] - target[lead])
        thr = value / 100.0 * apo[lead]
    else:
        for r in range(npts):
            dist[r] = np.abs(qd[r, lead])
        thr = value / 100.0 * speed[lead] * vel_percent / 100.0
    for k in range(npts):
        if dist[k] < thr:
            if k == 0:
                return grid[0]
            d0, d1 = dist[k - 1], dist[k]
            return grid[k - 1] + (grid[k] - grid[k - 1]) * (d0 - thr) / (d0 - d1)
    return dur


@njit(cache=True)
def superposed_sources(paths, durs, moving, points, segs, half, step, speed, apo, chain, end, src, meta):
    """:meth:`.controller.ControllerMotion._superposed` without a speed-limited delay, from the
    segments' ruckig paths (S, 5, 9) and planned durations (S,): every PTP's pieces with its
    lead into ``src`` (6, S, 6, 11): s, j, p, v, a, cum), and into ``meta`` (2 S + 2,) the switch
    times (NaN: none), the segments' begins, the planned end and the last segment's local switch
    time (NaN: it does not blend). ``segs`` (S, 4): per segment its approximation's mode (CDIS,
    CPTP, CVEL), value, whether it blends (1.0) and its VEL %. ``chain`` (7, 6), for the C_DIS
    blend start's TCP distance: the DH angles' sign, offset and theta offset (theta = A sign +
    offset + theta offset), d, a [mm], cos and sin alpha; ``end`` (4, 4) the flange (and tool) in
    DH frame 6."""
    n_seg = durs.shape[0]
    blends = segs[:, 2] != 0.0
    alone = np.empty((6, 6, PIECES + 1))
    t0, last_end = 0.0, 0.0
    end_switch = np.nan
    for n in range(n_seg):
        dur = durs[n]
        q0, target = points[n], points[n + 1]
        meta[n_seg + n] = t0
        _pieces_into(paths[n], dur, moving[n], q0, target, t0, True, src[0, n], src[1, n], src[2, n],
                     src[3, n], src[4, n], src[5, n])
        last_end = max(last_end, t0 + dur)
        final = n == n_seg - 1
        meta[n] = np.nan
        if (final and not (blends[n] and dur > 0.0)) or not blends[n] or dur == 0.0:
            t0 += dur
            continue
        _pieces_into(paths[n], dur, moving[n], q0, target, 0.0, False, alone[0], alone[1], alone[2],
                     alone[3], alone[4], alone[5])
        ts = _switch(alone[0], alone[1], alone[2], alone[3], alone[4], alone[5], dur, target, half, step,
                     int(segs[n, 0]), segs[n, 1], segs[n, 3], speed, apo, chain, end)
        if final:
            end_switch = ts
            t0 += dur
            continue
        t0 += ts
        meta[n] = t0
    meta[2 * n_seg] = max(last_end, t0)
    meta[2 * n_seg + 1] = end_switch


@njit(cache=True)
def superposed_samples(src, points, t, filt, out):
    """The sum of the sources' displacements from the start (``points[0]``) at sorted times t
    (M,), each source moving-averaged over ``filt`` [s] (0: raw setpoints), as
    :func:`.controller._sum` adds them: out (3, M, 6) position, speed, acceleration."""
    n_src = src.shape[1]
    m = t.shape[0]
    one = np.empty((4, m, 6))
    start = points[0]
    for n in range(n_src):
        s, j, p, v, a, cum = src[0, n], src[1, n], src[2, n], src[3, n], src[4, n], src[5, n]
        q0 = points[n]
        if filt > 0.0:
            _filtered_kernel(s, j, p, v, a, cum, t, filt, q0, one)
        else:
            _raw_kernel(s, j, p, v, a, cum, t, one)
        for r in range(m):
            for i in range(6):
                if n_src == 1:
                    out[0, r, i] = one[0, r, i] + (start[i] - q0[i])
                    out[1, r, i], out[2, r, i] = one[1, r, i], one[2, r, i]
                elif n == 0:
                    out[0, r, i] = start[i] + (one[0, r, i] - q0[i])
                    out[1, r, i], out[2, r, i] = 0.0 + one[1, r, i], 0.0 + one[2, r, i]
                else:
                    out[0, r, i] = out[0, r, i] + (one[0, r, i] - q0[i])
                    out[1, r, i], out[2, r, i] = out[1, r, i] + one[1, r, i], out[2, r, i] + one[2, r, i]


@njit(cache=True)
def segments_at(t, begins, vel_percent, speed, seg, limit):
    """Per sample time (sorted, M,) the segment commanding it (the last whose begin it has
    reached; ``begins`` (S,) non-decreasing) into ``seg`` (M,), and the axis speed limits x its
    VEL % / 100 into ``limit`` (M, 6)."""
    n_seg = begins.shape[0]
    k = 0
    for r in range(t.shape[0]):
        while k + 1 < n_seg and begins[k + 1] <= t[r]:
            k += 1
        seg[r] = k
        share = vel_percent[k] / 100.0
        for i in range(6):
            limit[r, i] = speed[i] * share
