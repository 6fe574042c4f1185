"""From a recorded trace to axis speed, acceleration and power (domain.md section 7).

Speeds come from the difference quotient, accelerations from the central second difference,
both low-passed by a zero-phase Butterworth filter (``scipy.signal.butter`` + ``filtfilt``,
10 Hz at 250 Hz sampling as in the thesis). The default order is 4: run forwards and
backwards it is flat to 0.4 % up to 5 Hz, where a rest-to-rest move of about a second has all
its content, so the filter changes the measured energy by much less than 1 %; order 2 already
takes 6 % off at 5 Hz. Torques are used as recorded (their noise averages out in P = tau*qdot).

The sample step must be uniform: jitter of up to ``STEP_TOLERANCE`` of the step is accepted;
gaps of whole missing samples (lost telegrams, skipped lines) up to ``MAX_GAP_SAMPLES`` are
filled by linear interpolation and counted; anything else is an error naming the line.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import butter, filtfilt

from ..errors import KrlDataError
from .read import Trace

DEFAULT_CUTOFF_HZ = 10.0
DEFAULT_ORDER = 4
STEP_TOLERANCE = 0.05  # relative jitter accepted in the sample step
MAX_GAP_SAMPLES = 5  # at most this many consecutive missing samples are interpolated


@dataclass
class Signals:
    """Uniformly sampled motion of one trace. Shapes: (N,) and (N, 6).

    ``q_rad`` [rad], ``qd`` [rad/s], ``qdd`` [rad/s^2] (controller axis signs), ``tau`` [Nm],
    ``power`` [W] = tau * qd per axis; ``dt`` [s]; ``filled`` how many samples were interpolated.
    """

    time_s: np.ndarray
    dt: float
    q_rad: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    power: np.ndarray
    filled: int = 0


def uniform_step(trace: Trace) -> tuple[float, np.ndarray]:
    """The sample step [s] and, per interval, how many steps it spans (1 = no gap) (N-1,)."""
    steps = np.diff(trace.time_s)
    if steps.size == 0:
        raise KrlDataError("a single sample, no motion to measure", trace.path, int(trace.lines[0]))
    dt = float(np.median(steps))
    count = np.rint(steps / dt)
    off = np.abs(steps - count * dt) > STEP_TOLERANCE * dt
    too_long = count > MAX_GAP_SAMPLES + 1
    bad = np.flatnonzero(off | too_long | (count < 1))
    if bad.size:
        k = int(bad[0]) + 1
        raise KrlDataError(
            f"sample step {steps[k - 1] * 1e3:.4g} ms here, {dt * 1e3:.4g} ms elsewhere: the trace "
            f"must be sampled uniformly (gaps of up to {MAX_GAP_SAMPLES} missing samples are filled)",
            trace.path, int(trace.lines[k]))
    return dt, count.astype(int)


def resample(trace: Trace) -> tuple[np.ndarray, float, np.ndarray, np.ndarray, int]:
    """``(time_s, dt, q_deg, tau_nm, filled)`` on a uniform grid; gaps linearly interpolated."""
    dt, count = uniform_step(trace)
    index = np.concatenate([[0], np.cumsum(count)])  # grid index of every recorded sample
    grid = np.arange(index[-1] + 1)
    if len(grid) == len(trace):
        return trace.time_s - trace.time_s[0], dt, trace.q_deg, trace.tau_nm, 0
    q = np.column_stack([np.interp(grid, index, trace.q_deg[:, j]) for j in range(6)])
    tau = np.column_stack([np.interp(grid, index, trace.tau_nm[:, j]) for j in range(6)])
    return grid * dt, dt, q, tau, len(grid) - len(trace)


def lowpass(x: np.ndarray, dt: float, cutoff_hz: float = DEFAULT_CUTOFF_HZ,
            order: int = DEFAULT_ORDER) -> np.ndarray:
    """Zero-phase Butterworth low pass along axis 0 of ``x`` (N, ...) sampled every ``dt`` s."""
    nyquist = 0.5 / dt
    if not 0 < cutoff_hz < nyquist:
        raise KrlDataError(f"cutoff {cutoff_hz} Hz must lie between 0 and the Nyquist frequency "
                           f"{nyquist:.4g} Hz")
    b, a = butter(order, cutoff_hz / nyquist)
    padlen = 3 * max(len(a), len(b))
    if len(x) <= padlen:
        raise KrlDataError(f"trace too short to filter: {len(x)} samples, need more than {padlen}")
    return filtfilt(b, a, x, axis=0)


def derivatives(q: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Speed (central difference quotient) and acceleration (central second difference), (N, 6).

    The central quotient keeps the speed on the same time stamps as the torque (a forward
    quotient would lag by half a step); the ends use one-sided differences.
    """
    qd = np.gradient(q, dt, axis=0)
    qdd = np.empty_like(q)
    qdd[1:-1] = (q[2:] - 2.0 * q[1:-1] + q[:-2]) / dt**2
    qdd[0], qdd[-1] = qdd[1], qdd[-2]
    return qd, qdd


def process(trace: Trace, cutoff_hz: float = DEFAULT_CUTOFF_HZ, order: int = DEFAULT_ORDER) -> Signals:
    """Trace -> uniformly sampled angles, filtered speeds and accelerations, power per axis."""
    time_s, dt, q_deg, tau, filled = resample(trace)
    q = np.radians(q_deg)
    qd, qdd = derivatives(q, dt)
    try:
        qd = lowpass(qd, dt, cutoff_hz, order)
        qdd = lowpass(qdd, dt, cutoff_hz, order)
    except KrlDataError as exc:
        raise KrlDataError(exc.message, trace.path) from None
    return Signals(time_s, dt, q, qd, qdd, tau, tau * qd, filled)
