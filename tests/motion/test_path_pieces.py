"""_path_pieces' phase starts summed in plain floats: the same array as numpy's cumsum gave,
bit for bit, on ruckig plans from rest (the synchronous PTP's path) and with a brake profile."""

from __future__ import annotations

import numpy as np
import pytest
import ruckig

from krlopt.motion.controller import _path_pieces


def _numpy_pieces(pr):
    """The former implementation: numpy's cumulative sum of the phase durations."""
    b = pr.brake
    bdur = b.duration
    out = np.array([[0.0, b.t[0], bdur, *pr.t[:-1]], [*b.j, *pr.j], [*b.p, *pr.p[:7]],
                    [*b.v, *pr.v[:7]], [*b.a, *pr.a[:7]]])
    out[0, 3:] = bdur + np.cumsum(out[0, 3:])
    if bdur == 0.0:
        out[2:, :2] = out[2:, 2:3]
        out[1, :2] = 0.0
    return out


def _profile(v0, a0, vmax, amax, brake, jerk):
    gen, inp, traj = ruckig.Ruckig(1), ruckig.InputParameter(1), ruckig.Trajectory(1)
    inp.current_position, inp.target_position = [0.0], [1.0]
    inp.current_velocity, inp.current_acceleration = [v0], [a0]
    inp.max_velocity, inp.max_jerk = [vmax], [jerk]
    inp.max_acceleration, inp.min_acceleration = [amax], [-brake]
    assert gen.calculate(inp, traj) in (ruckig.Result.Working, ruckig.Result.Finished)
    return traj.profiles[0][0]


@pytest.mark.parametrize("seed", range(6))
def test_path_pieces_equal_the_numpy_cumsum_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    for _ in range(40):
        vmax, amax, brake, jerk = rng.uniform(0.3, 3.0), rng.uniform(0.5, 8.0), rng.uniform(0.5, 8.0), \
            rng.uniform(2.0, 60.0)
        fast = rng.random() < 0.4  # above the speed limit: ruckig brakes first
        v0 = vmax * rng.uniform(1.2, 2.0) if fast else 0.0
        pr = _profile(v0, 0.0, vmax, amax, brake, jerk)
        assert _path_pieces(pr).tobytes() == _numpy_pieces(pr).tobytes()
    assert _profile(3.0, 0.0, 1.0, 2.0, 2.0, 20.0).brake.duration > 0.0  # the brake case occurs
