"""Via-point trajectories: each axis a 6th-order polynomial (domain.md section 5).

Every axis runs from rest at ``start`` (t = 0) through ``via`` at t_e/2 to rest at ``end``
(t = t_e): q, q' and q'' are given at both ends (q' = q'' = 0) and q at the middle, seven
conditions for the seven coefficients. The path is linear in the three boundary values, so
``q(t) = start * b_s(t) + via * b_v(t) + end * b_e(t)``; :class:`Basis` holds these weights
and their time derivatives on the sample grid, which makes dq/dvia exact and cheap
(``Basis.pos[:, 1]`` for every axis, no coupling between axes).

With the via at the midpoint of start and end the polynomial is the symmetric quintic
rest-to-rest move, i.e. the original PTP path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

DEFAULT_STEP_S = 0.004
_CONDITIONS = np.array(
    # rows: q(0), q'(0), q''(0), q(1/2), q(1), q'(1), q''(1) of p(s) = sum c_n s^n, n = 0..6
    [
        [1, 0, 0, 0, 0, 0, 0],
        [0, 1, 0, 0, 0, 0, 0],
        [0, 0, 2, 0, 0, 0, 0],
        [1, 0.5, 0.25, 0.125, 0.0625, 0.03125, 0.015625],
        [1, 1, 1, 1, 1, 1, 1],
        [0, 1, 2, 3, 4, 5, 6],
        [0, 0, 2, 6, 12, 20, 30],
    ],
    dtype=float,
)
# Coefficients (7, 3) of the unit polynomials for start, via and end.
_COEFFS = np.linalg.solve(_CONDITIONS, np.eye(7)[:, [0, 3, 4]])


def sample_times(duration: float, step: float = DEFAULT_STEP_S) -> np.ndarray:
    """Sample instants (N,) [s]: 0, step, 2 step, ... and t_e itself as the last one."""
    if not (math.isfinite(duration) and duration > 0):  # math: a scalar's checks without numpy's calls
        raise ValueError(f"move duration must be positive, got {duration!r}")
    if not (math.isfinite(step) and 0 < step <= duration):
        raise ValueError(f"sample step must be in (0, duration], got {step!r}")
    n = math.floor(duration / step + 1e-9)
    last = step * float(n)  # what step * np.arange(n + 1) ends with
    extra = duration - last > 1e-9 * step
    t = np.arange(n + 1 + extra, dtype=float)
    t *= step
    t[-1] = duration
    return t


@dataclass(frozen=True)
class Basis:
    """Weights of (start, via, end) on a sample grid.

    ``pos``, ``vel``, ``acc``: (N, 3) so that for one axis ``q = pos @ [start, via, end]``,
    ``q' = vel @ [...]`` [unit/s], ``q'' = acc @ [...]`` [unit/s^2].
    """

    t: np.ndarray  # (N,) [s]
    duration: float  # [s]
    step: float  # [s], the sample spacing
    pos: np.ndarray  # (N, 3)
    vel: np.ndarray  # (N, 3) [1/s]
    acc: np.ndarray  # (N, 3) [1/s^2]

    @property
    def samples(self) -> int:
        return len(self.t)

    @property
    def energy_dt(self) -> float:
        """The dt [s] of the energy sums E = sum_k P(t_k) dt: t_e / N, i.e. E = t_e * mean(P).

        This is the thesis' convention (its figures and domain.md's reference figures follow
        it); it is N/(N-1) below the trapezoid integral, 0.33 % at 301 samples.
        """
        return self.duration / len(self.t)


@lru_cache(maxsize=64)
def basis(duration: float, step: float = DEFAULT_STEP_S) -> Basis:
    """The polynomial weights for a move of ``duration`` [s] sampled every ``step`` [s] (cached)."""
    t = sample_times(duration, step)
    s = t / duration
    n = np.arange(7)
    powers = s[:, None] ** n  # (N, 7)
    d1 = np.zeros_like(powers)
    d1[:, 1:] = n[1:] * powers[:, :-1]
    d2 = np.zeros_like(powers)
    d2[:, 2:] = n[2:] * (n[2:] - 1) * powers[:, :-2]
    b = Basis(
        t=t,
        duration=float(duration),
        step=float(step),
        pos=powers @ _COEFFS,
        vel=d1 @ _COEFFS / duration,
        acc=d2 @ _COEFFS / duration**2,
    )
    for arr in (b.t, b.pos, b.vel, b.acc):
        arr.setflags(write=False)
    return b


@dataclass(frozen=True)
class Trajectory:
    """Sampled axis values; units follow the inputs (deg -> deg/s, deg/s^2)."""

    t: np.ndarray  # (N,) [s]
    q: np.ndarray  # (N, 6)
    qd: np.ndarray  # (N, 6)
    qdd: np.ndarray  # (N, 6)
    duration: float
    step: float


def midpoint(start, end) -> np.ndarray:
    """The via point (6,) that reproduces the original PTP move."""
    return 0.5 * (np.asarray(start, dtype=float) + np.asarray(end, dtype=float))


def boundary(start, via, end) -> np.ndarray:
    """Stack the boundary values into (3, 6)."""
    return np.vstack([np.asarray(start, float), np.asarray(via, float), np.asarray(end, float)])


def trajectory(start, end, via=None, duration: float = 1.2, step: float = DEFAULT_STEP_S) -> Trajectory:
    """Sample the move start -> via (at t_e/2) -> end; ``via=None`` is the midpoint. (N, 6) each."""
    start = np.asarray(start, dtype=float)
    end = np.asarray(end, dtype=float)
    via = midpoint(start, end) if via is None else np.asarray(via, dtype=float)
    b = basis(float(duration), float(step))
    values = boundary(start, via, end)
    return Trajectory(b.t, b.pos @ values, b.vel @ values, b.acc @ values, b.duration, b.step)
