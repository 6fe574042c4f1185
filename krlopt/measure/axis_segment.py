"""Moves of a recording found by axis motion (not by power), or by its motion events, and how
every recorded move is timed, whatever the format (KUKA.Trace, CSV, RSI log): :func:`window_move`.

**What a recorded move's duration is** (the quantity the forecast predicts: the controller
model's ``duration_s``, from the start of the motion to standstill at its target,
:mod:`krlopt.motion.timing`):

- its **start** is where the axes leave their rest position: the deviation from rest
  extrapolated back to zero (:func:`onset`), the forecast's t = 0 (the setpoint leaves rest; a
  causal setpoint filter moves the axes from that instant on, however slowly);
- its **end** is **standstill** at the rest position it arrives at (:func:`standstill`), timed
  as the controller model times its own:

  - an approach that *arrives* (its last per cent fits a power law d = c (t_end - t)^p with
    p <= ``P_SETTLE``: a jerk-limited stop arrives like p = 3, behind a moving average 4-5)
    ends at its arrival, extrapolated like the start, as the model's moving-average filter
    times its standstill (the planned end + T);
  - an approach that *settles* (its smoothed last part, above the noise and over at least
    ``SETTLE_SAMPLES`` samples, best fitted by a larger power: the exponential approach
    behind a lag, which never arrives; its extrapolated "arrival" moved with the noise and the
    rest estimate by tens of ms) ends the last time an axis is farther than the standstill
    tolerance from its rest, as the model's lag and first-/second-order filters time theirs.
    The tolerance is the model's own (``[motion] standstill_tolerance_deg`` of the robot
    description, 0.01 deg), raised to the recording's position noise where that is larger; the
    positions are smoothed first (zero-phase, quadratic over ``SMOOTH_S``) so that the noise
    does not delay the last crossing, which is interpolated between samples, on a 4 ms and on
    a 12 ms time base alike.

Where the move blends into the next motion (motion info, below) it ends where the drive takes
up the next motion instead, as the forecast's blended end lasts until the next motion starts.

- :func:`segment_by_motion`: rests are where every axis is slower than ``rest_speed_deg_s``;
  a run of motion between two rests is a move (runs shorter than ``min_duration_s`` dropped).
- :func:`segment_by_events`: one move per START event of the motion info (PROG.TXT), in the
  window from its TIME to the next START's TIME (or the end of the recording). A motion whose
  axes do not move is kept, with zero duration, so every programmed motion is accounted for.
  Motions blended into each other (the axes still move where the next one's window begins) are
  split where the drive takes up the next motion: at the next START's TIME plus the lag from
  TIME to motion that the first motion of the blended run showed (20-80 ms on a KR C4), so
  both are timed on the drive's clock; the two meet there.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.signal import savgol_coeffs, savgol_filter

EPS_MIN_DEG = 0.002  # position tolerance: at least this [deg] ...
EPS_MAX_DEG = 0.05  # ... at most this, and 5x the recording's noise in between
REST_SAMPLES = 5  # the rest position: the median of at least this many samples at a window's end ...
REST_S = 0.1  # ... and of the last (first) this many seconds of it, where the window is long enough
STANDSTILL_DEG = 0.01  # the controller model's default [motion] standstill_tolerance_deg
SMOOTH_S = 0.08  # the standstill test's zero-phase smoothing window (quadratic, Savitzky-Golay)


@dataclass(frozen=True)
class AxisMove:
    """One move: ``first``/``last`` sample indices (inclusive, the energy window), ``start_s``
    and ``end_s`` interpolated times, ``event`` the index of its START event (or None)."""

    first: int
    last: int
    start_s: float
    end_s: float
    event: int | None = None
    blended_in: bool = False  # the axes were moving where its window began (blended from the last)
    blended_out: bool = False  # ... still moving where it ended (blended into the next)

    @property
    def moved(self) -> bool:
        return self.end_s > self.start_s


def noise_deg(q_deg: np.ndarray) -> float:
    """A robust estimate of the position noise [deg]: the lower quartile of |second differences|."""
    if len(q_deg) < 3:
        return 0.0
    d2 = np.abs(np.diff(q_deg, 2, axis=0)).max(axis=1)
    return float(np.percentile(d2, 25)) / 2.0


def tolerance_deg(q_deg: np.ndarray) -> float:
    """The recording's position tolerance [deg] (before the per-move travel share)."""
    return float(np.clip(5.0 * noise_deg(q_deg), EPS_MIN_DEG, EPS_MAX_DEG))


def _first_crossing(t: np.ndarray, dev: np.ndarray, level: float) -> float | None:
    """The interpolated time where ``dev`` first rises above ``level`` (None: never)."""
    above = np.flatnonzero(dev > level)
    if not above.size:
        return None
    k = int(above[0])
    if k == 0:
        return float(t[0])
    span = dev[k] - dev[k - 1]
    share = (level - dev[k - 1]) / span if span > 0 else 0.0
    return float(t[k - 1] + share * (t[k] - t[k - 1]))


P_MIN, P_MAX = 1.5, 8.0  # the power a smooth start may grow with (3: jerk-limited; more: filtered)
P_DEFAULT = 3.0
POWER_LAW_SHARE = 0.02  # the share of a move's travel its start is extrapolated from, at most


FIT_POWERS = np.arange(1.5, 8.01, 0.25)
# An approach that fits a power above P_SETTLE best (of powers up to 12) settles rather than
# arrives: a jerk-limited stop arrives like p = 3, behind a moving average 4-5; a lag's exponential
# approach fits the largest powers tried (11-12 on the synthetic robot's recordings)
SETTLE_POWERS = np.arange(1.5, 12.01, 0.25)
P_SETTLE = 8.0
SETTLE_WINDOW = 16  # ... fitted from eps to this many eps (the last part of the approach, where a lag shows)
SETTLE_SAMPLES = 6  # ... over at least this many samples (fewer: it arrives, as a short move's end does)


def _fitted_power_law(t: np.ndarray, dev: np.ndarray, low: float, high: float,
                      powers: np.ndarray = FIT_POWERS, min_samples: int = 3) -> tuple[float, float] | None:
    """(t0, p) of d = c (t - t0)^p fitted by least squares to the samples from the first above
    ``low`` to the first above ``high`` (each of ``powers`` tried, 1.5..8: d^(1/p) is then a line
    in t, whose zero is t0; the power with the smallest residual in d wins); None: fewer than
    ``min_samples`` samples."""
    above_low = np.flatnonzero(dev > low)
    above_high = np.flatnonzero(dev > high)
    if not above_low.size or not above_high.size:
        return None
    a, b = int(above_low[0]), int(above_high[0])
    if b - a + 1 < min_samples:
        return None
    tt, dd = t[a:b + 1], dev[a:b + 1]
    best = None
    for p in powers:
        slope, intercept = np.polyfit(tt, dd ** (1.0 / p), 1)
        if not slope > 0:
            continue
        t0 = -intercept / slope
        model = np.clip(slope * (tt - t0), 0, None) ** p
        residual = float(np.sum((model - dd) ** 2))
        if best is None or residual < best[0]:
            best = (residual, float(t0), float(p))
    return None if best is None else best[1:]


def _fitted_onset(t: np.ndarray, dev: np.ndarray, low: float, high: float) -> float | None:
    """t0 of :func:`_fitted_power_law`."""
    fit = _fitted_power_law(t, dev, low, high)
    return None if fit is None else fit[0]


def _fit_window(dev: np.ndarray, eps: float) -> float:
    """The top of the power-law fit window: min(64 eps, 2 % of the travel), at least 16 eps."""
    return max(16 * eps, min(64 * eps, POWER_LAW_SHARE * float(dev.max())))


def onset(t: np.ndarray, dev: np.ndarray, eps: float) -> float | None:
    """When ``dev`` (the largest axis deviation from the rest position) starts to grow.

    First, d = c (t - t0)^p is fitted by least squares to the samples between eps and
    min(64 eps, 2 % of the travel), at least 16 eps (:func:`_fitted_onset`): many samples
    average the noise out. Where they are too few, or the fit lands outside the window, the
    crossing times below give it.

    A smooth start grows like a power of the time, d = c (t - t0)^p (p = 3 for a jerk-limited
    start, more behind a setpoint filter), so a threshold crossing comes late. The times
    t1, t2, t3 where d crosses L, 4 L and 16 L are then in geometric progression from t0,
    whatever p: t0 = (t1 t3 - t2^2) / (t1 + t3 - 2 t2). The levels start at L = 4 eps where 16 L
    stays within 2 % of the travel (at eps the noise still shifts the crossing, and the estimate
    with it; beyond the first per cent the start no longer grows as a power), else at eps.
    Where the progression implies a power outside 1.5..8 (noise, a short move) t0 is
    extrapolated from t1 and t2 with p = 3; where even that fails the first crossing is it."""
    first = _first_crossing(t, dev, eps)
    if first is None:
        return None
    fitted = _fitted_onset(t, dev, eps, _fit_window(dev, eps))
    step = float(t[1] - t[0]) if len(t) > 1 else 0.0
    if fitted is not None and float(t[0]) - step <= fitted <= first:
        return max(fitted, float(t[0]))
    # the power law holds at the very start only: the top level stays within 2 % of the travel
    level = 4 * eps if 64 * eps <= POWER_LAW_SHARE * float(dev.max()) else eps
    t1 = _first_crossing(t, dev, level)
    t2, t3 = _first_crossing(t, dev, 4 * level), _first_crossing(t, dev, 16 * level)
    if t1 is None or t2 is None or not t2 > t1:
        return first
    # a start up to a sample before the window's first is the window's first (rounding)
    step = float(t[1] - t[0]) if len(t) > 1 else 0.0
    lowest = max(float(t[0]) - step, t1 - 3 * ((t3 if t3 is not None else t2) - t1))
    if t3 is not None and t1 + t3 - 2 * t2 > 1e-9:
        t0 = (t1 * t3 - t2 * t2) / (t1 + t3 - 2 * t2)
        ratio = (t2 - t0) / (t1 - t0) if t1 > t0 else 0.0
        if lowest <= t0 <= first and ratio > 1.0 and P_MIN <= np.log(4.0) / np.log(ratio) <= P_MAX:
            return max(float(t0), float(t[0]))
    r = 4.0 ** (1.0 / P_DEFAULT)
    t0 = (r * t1 - t2) / (r - 1.0)
    return max(float(t0), float(t[0])) if lowest <= t0 <= first else first


def rest_samples(n_window: int, dt: float) -> int:
    """How many samples at a window's end give its rest position (their median)."""
    return max(1, min(max(REST_SAMPLES, int(round(REST_S / dt))), n_window // 4))


def _smoothed(q_deg: np.ndarray, dt: float) -> np.ndarray:
    """``q_deg`` smoothed zero-phase (quadratic Savitzky-Golay over ``SMOOTH_S``), where long enough."""
    width = int(round(SMOOTH_S / dt)) | 1
    if width < 5 or len(q_deg) <= width:
        return q_deg
    return savgol_filter(q_deg, width, 2, axis=0)


def standstill_tolerance(q_deg: np.ndarray, standstill_deg: float = STANDSTILL_DEG) -> float:
    """The standstill tolerance [deg] for a recording: ``standstill_deg``, or its noise where larger."""
    return max(float(standstill_deg), noise_deg(q_deg))


def standstill_note(q_deg: np.ndarray, standstill_deg: float = STANDSTILL_DEG) -> str | None:
    """What was assumed where the recording's noise raises the standstill tolerance, else None."""
    tolerance = standstill_tolerance(q_deg, standstill_deg)
    if tolerance <= standstill_deg:
        return None
    return (f"standstill within {tolerance:.3g} deg, the recording's position noise, not the model's "
            f"{standstill_deg:g} deg: a move that settles is timed to that")


def settles(t: np.ndarray, dev: np.ndarray, eps: float) -> bool:
    """Whether an approach (``dev``, the deviation from the rest it arrives at, over ``t``) settles
    rather than arrives: no power law of a finite arrival fits its last per cent (the best power
    is above ``P_SETTLE``), as behind a lag filter, whose approach is exponential."""
    fit = _fitted_power_law(-t[::-1], dev[::-1], eps, SETTLE_WINDOW * eps, SETTLE_POWERS, SETTLE_SAMPLES)
    return fit is not None and fit[1] >= P_SETTLE


def _tolerance_crossing(t: np.ndarray, dev: np.ndarray, tolerance: float) -> float | None:
    """The last time (interpolated) ``dev`` is above ``tolerance``; None: never."""
    out = np.flatnonzero(dev > tolerance)
    if not out.size:
        return None
    k = int(out[-1])
    if k + 1 >= len(t):
        return float(t[k])
    share = (dev[k] - tolerance) / (dev[k] - dev[k + 1]) if dev[k] > dev[k + 1] else 0.0
    return float(t[k] + share * (t[k + 1] - t[k]))


def standstill(t: np.ndarray, part: np.ndarray, eps: float, tolerance: float,
               after_s: float | None = None) -> float | None:
    """When the axes of a window ``part`` (at rest at its end) come to standstill there (the
    module's definition): the arrival extrapolated along the approach (:func:`onset`, backwards)
    where it arrives, else the last time an axis of the smoothed positions is farther than
    ``tolerance`` from its rest (``after_s``: not before this); None where no axis ever was.
    Whether it settles is judged on the smoothed positions, above their (smaller) noise."""
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    rest = np.median(part[-max(1, min(REST_SAMPLES, len(part) // 4)):], axis=0)
    dev = np.abs(part - rest).max(axis=1)
    smooth = _smoothed(part, dt)
    settled_rest = np.median(part[-rest_samples(len(part), dt):], axis=0)  # a settled rest: more samples
    smooth_dev = np.abs(smooth - settled_rest).max(axis=1)
    if settles(t, smooth_dev, max(EPS_MIN_DEG, eps * _noise_gain(len(part), dt))):
        end = _tolerance_crossing(t, smooth_dev, tolerance)
    else:
        back = onset(-t[::-1], dev[::-1], eps)
        end = None if back is None else -back
    return end if end is None or after_s is None else max(end, after_s)


def _noise_gain(n: int, dt: float) -> float:
    """How much of white noise :func:`_smoothed` leaves (the rms of its centre coefficients)."""
    width = int(round(SMOOTH_S / dt)) | 1
    if width < 5 or n <= width:
        return 1.0
    return float(np.sqrt(np.sum(savgol_coeffs(width, 2) ** 2)))


def window_move(t: np.ndarray, q_deg: np.ndarray, lo: int, hi: int, eps: float,
                event: int | None = None, tolerance: float = STANDSTILL_DEG) -> AxisMove:
    """The move inside samples ``lo`` .. ``hi - 1``, at rest at ``q[lo]`` before and ``q[hi-1]``
    after: from its onset to its standstill (the module's definition, above; ``tolerance``:
    :func:`standstill_tolerance` of the recording)."""
    part, times = q_deg[lo:hi], t[lo:hi]
    before = np.median(part[:max(1, min(REST_SAMPLES, len(part) // 4))], axis=0)  # noise averaged out
    start = onset(times, np.abs(part - before).max(axis=1), eps)
    end = None if start is None else standstill(times, part, eps, tolerance, start)
    if start is None or end is None or not end > start:
        return AxisMove(lo, lo, float(t[lo]), float(t[lo]), event)
    first = max(lo, int(np.searchsorted(t, start, side="right")) - 1)
    last = min(hi - 1, int(np.searchsorted(t, end, side="left")))
    return AxisMove(first, last, start, end, event)


def segment_by_motion(t: np.ndarray, q_deg: np.ndarray, qd_deg_s: np.ndarray, *,
                      rest_speed_deg_s: float = 1.0, min_duration_s: float = 0.1,
                      standstill_deg: float = STANDSTILL_DEG) -> list[AxisMove]:
    """Moves between rests (every axis slower than ``rest_speed_deg_s``, filtered speeds)."""
    moving = np.abs(qd_deg_s).max(axis=1) >= rest_speed_deg_s
    edges = np.diff(np.concatenate([[0], moving.astype(np.int8), [0]]))
    runs = np.column_stack([np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1])
    dt = float(np.median(np.diff(t)))
    runs = [r for r in runs if (r[1] - r[0]) * dt >= min_duration_s]
    eps, tolerance = tolerance_deg(q_deg), standstill_tolerance(q_deg, standstill_deg)
    moves = []
    for k, (a, b) in enumerate(runs):
        lo = 0 if k == 0 else (runs[k - 1][1] + a) // 2
        hi = len(t) if k == len(runs) - 1 else (b + runs[k + 1][0]) // 2 + 1
        move = window_move(t, q_deg, int(lo), int(hi), eps, tolerance=tolerance)
        if move.moved:
            moves.append(move)
    return moves


def timed_runs(t: np.ndarray, q_deg: np.ndarray, runs,
               standstill_deg: float = STANDSTILL_DEG) -> list[AxisMove]:
    """Moves found otherwise (``runs``: (K, 2) first/last sample, e.g. by power), each timed by
    :func:`window_move` in the window reaching halfway to its neighbours; a run whose axes do
    not move keeps its samples' times."""
    eps, tolerance = tolerance_deg(q_deg), standstill_tolerance(q_deg, standstill_deg)
    moves = []
    for k, (a, b) in enumerate(runs):
        lo = 0 if k == 0 else (int(runs[k - 1][1]) + int(a)) // 2
        hi = len(t) if k == len(runs) - 1 else (int(b) + int(runs[k + 1][0])) // 2 + 1
        move = window_move(t, q_deg, lo, hi, eps, tolerance=tolerance)
        move = move if move.moved else AxisMove(int(a), int(b), float(t[a]), float(t[b]))
        if moves and move.first <= moves[-1].last:  # moves meeting at a stop share no sample
            move = replace(move, first=min(moves[-1].last + 1, move.last))
        moves.append(move)
    return moves


MAX_LAG_S = 0.15  # a drive lag from TIME to motion longer than this is not taken for one


def _moving(q_deg: np.ndarray, a: int, b: int, eps: float) -> bool:
    """Whether the axes travel more than 2 eps between samples ``a`` and ``b``."""
    a, b = max(0, a), min(len(q_deg) - 1, b)
    return b > a and float(np.abs(q_deg[b] - q_deg[a]).max()) > 2 * eps


def segment_by_events(t: np.ndarray, q_deg: np.ndarray, starts_s: list[float],
                      standstill_deg: float = STANDSTILL_DEG) -> list[AxisMove]:
    """One move per START time in ``starts_s`` (sorted): from it to the next one."""
    eps, tolerance = tolerance_deg(q_deg), standstill_tolerance(q_deg, standstill_deg)
    moves, windows = [], []
    for k, time_s in enumerate(starts_s):
        lo = int(np.clip(np.searchsorted(t, time_s), 0, len(t) - 1))
        following = starts_s[k + 1] if k + 1 < len(starts_s) else None
        hi = len(t) if following is None else int(np.clip(np.searchsorted(t, following), lo + 1, len(t)))
        moves.append(window_move(t, q_deg, lo, hi, eps, event=k, tolerance=tolerance))
        windows.append((lo, hi))
    lag = 0.0
    for k in range(len(moves)):
        lo, hi = windows[k]
        blended_in = k > 0 and moves[k - 1].blended_out
        if not blended_in and moves[k].moved:
            lag = float(np.clip(moves[k].start_s - starts_s[k], 0.0, MAX_LAG_S))
        blended_out = k + 1 < len(moves) and _moving(q_deg, hi - 1 - REST_SAMPLES, hi - 1, eps) \
            and _moving(q_deg, hi, hi + REST_SAMPLES, eps)
        move = moves[k]
        start = moves[k - 1].end_s if blended_in else move.start_s
        end = min(float(t[-1]), starts_s[k + 1] + lag) if blended_out else move.end_s
        if blended_in or blended_out:
            first = max(0, int(np.searchsorted(t, start, side="right")) - 1)
            last = min(len(t) - 1, max(first, int(np.searchsorted(t, end, side="left"))))
            move = AxisMove(first, last, start, max(start, end), k, blended_in, blended_out)
        moves[k] = move
    return moves
