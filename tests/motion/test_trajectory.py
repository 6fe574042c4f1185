"""The via-point polynomial: boundary conditions, sampling, the midpoint = original PTP quintic."""

import numpy as np
import pytest

from krlopt.motion.trajectory import basis, midpoint, sample_times, trajectory

START = np.array([-53.8, -70.34, 98.82, -69.87, -58.7, 55.7])
END = np.array([-7.61, -119.27, 88.49, 10.27, 32.41, -10.19])
VIA = np.array([-25.0, -96.07, 98.82, 10.27, -47.78, -10.19])


def test_thesis_grid_has_301_samples():
    t = sample_times(1.2, 0.004)
    assert len(t) == 301 and t[0] == 0 and t[-1] == pytest.approx(1.2, abs=1e-15)
    assert np.allclose(np.diff(t), 0.004)


def test_non_multiple_duration_ends_on_te():
    t = sample_times(1.001, 0.004)
    assert t[-1] == 1.001 and len(t) == 252
    assert np.diff(t)[:-1] == pytest.approx(0.004) and 0 < t[-1] - t[-2] < 0.004


@pytest.mark.parametrize("duration", [1.2, 0.8, 2.5])
def test_boundary_conditions(duration):
    tr = trajectory(START, END, VIA, duration, 0.004 if duration != 2.5 else 0.005)
    assert np.allclose(tr.q[0], START) and np.allclose(tr.q[-1], END)
    for arr in (tr.qd, tr.qdd):
        assert np.allclose(arr[0], 0, atol=1e-9) and np.allclose(arr[-1], 0, atol=1e-9)
    k = int(np.argmin(np.abs(tr.t - duration / 2)))
    assert tr.t[k] == pytest.approx(duration / 2)
    assert np.allclose(tr.q[k], VIA)


def test_midpoint_via_is_the_quintic_rest_to_rest_move():
    tr = trajectory(START, END, None, 1.2)
    s = tr.t / 1.2
    quintic = START + (END - START) * (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None]
    assert np.allclose(tr.q, quintic, atol=1e-10)
    # peak speed of the quintic: 15/8 * distance / duration, at t_e/2
    assert np.allclose(np.abs(tr.qd).max(axis=0), 1.875 * np.abs(END - START) / 1.2)


def test_derivatives_match_finite_differences_of_a_fine_grid():
    fine = trajectory(START, END, VIA, 1.2, 1e-5)
    qd_fd = np.gradient(fine.q, fine.t, axis=0)
    qdd_fd = np.gradient(fine.qd, fine.t, axis=0)
    assert np.allclose(fine.qd[1:-1], qd_fd[1:-1], atol=1e-4)
    assert np.allclose(fine.qdd[2:-2], qdd_fd[2:-2], atol=1e-2)


def test_linear_in_the_boundary_values_and_partition_of_unity():
    b = basis(1.2, 0.004)
    assert np.allclose(b.pos.sum(axis=1), 1) and np.allclose(b.vel.sum(axis=1), 0, atol=1e-9)
    a = trajectory(START, END, VIA, 1.2)
    c = trajectory(START, END, VIA + 1.0, 1.2)
    assert np.allclose(c.q - a.q, b.pos[:, [1]] * np.ones(6))
    assert np.allclose(c.qd - a.qd, b.vel[:, [1]] * np.ones(6))


def test_midpoint_helper():
    assert np.allclose(midpoint(START, END), (START + END) / 2)


@pytest.mark.parametrize("bad", [(0.0, 0.004), (1.2, 0.0), (1.2, 2.0), (float("nan"), 0.004)])
def test_bad_grids_raise(bad):
    with pytest.raises(ValueError):
        sample_times(*bad)


def test_sample_times_are_the_step_multiples_and_the_end_bit_for_bit():
    """0, step, 2 step, ... as step x k, then t_e (appended, or replacing a last multiple within
    1e-9 step of it): the grid the energies sum over, for random and grid-aligned durations."""
    rng = np.random.default_rng(5)
    durations = [*(rng.random(300) * 4 + 0.01), *(0.004 * k for k in range(1, 400)), 1.2 + 1e-13, 0.5 - 1e-13]
    for step in (0.001, 0.004, 0.008):
        for duration in (d for d in durations if d >= step):
            n = int(np.floor(duration / step + 1e-9))
            want = step * np.arange(n + 1)
            if duration - want[-1] > 1e-9 * step:
                want = np.append(want, duration)
            want[-1] = duration
            assert np.array_equal(sample_times(duration, step), want)
