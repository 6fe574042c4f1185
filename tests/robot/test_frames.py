"""KUKA frames against scipy's rotations (a second implementation) and round trips."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from krlopt.krl.model import Frame
from krlopt.robot.frames import (
    compose,
    frame_to_matrix,
    invert,
    matrices_to_frames,
    matrix_to_frame,
)

RNG = np.random.default_rng(11)


def _scipy_matrix(x, y, z, a, b, c):
    """Intrinsic Z-Y'-X'' = Rz(A) Ry(B) Rx(C), built by scipy."""
    m = np.eye(4)
    m[:3, :3] = Rotation.from_euler("ZYX", [a, b, c], degrees=True).as_matrix()
    m[:3, 3] = (x, y, z)
    return m


def _random_frames(n):
    pos = RNG.uniform(-2000, 2000, (n, 3))
    abc = np.column_stack([RNG.uniform(-180, 180, n), RNG.uniform(-90, 90, n), RNG.uniform(-180, 180, n)])
    return np.hstack([pos, abc])


def test_matrix_equals_scipy_composition():
    frames = _random_frames(500)
    ours = frame_to_matrix(frames)
    ref = np.array([_scipy_matrix(*f) for f in frames])
    assert np.abs(ours - ref).max() < 1e-12


def test_elementary_rotations():
    # A about z: x axis turns towards y
    m = frame_to_matrix((0, 0, 0, 90, 0, 0))
    assert np.allclose(m[:3, 0], [0, 1, 0])
    # B about y: x axis turns towards -z
    m = frame_to_matrix((0, 0, 0, 0, 90, 0))
    assert np.allclose(m[:3, 0], [0, 0, -1])
    # C about x: y axis turns towards z
    m = frame_to_matrix((0, 0, 0, 0, 0, 90))
    assert np.allclose(m[:3, 1], [0, 0, 1])


def test_frame_record_and_sequence_agree():
    f = Frame(x=10, y=-20, z=30, a=15, b=-40, c=170)
    assert np.array_equal(frame_to_matrix(f), frame_to_matrix([10, -20, 30, 15, -40, 170]))


def test_round_trip_angles():
    frames = _random_frames(2000)
    back = matrices_to_frames(frame_to_matrix(frames))
    assert np.abs(back - frames).max() < 1e-9
    single = matrix_to_frame(frame_to_matrix(frames[0]))
    assert np.allclose(single, frames[0], atol=1e-9)


def test_angle_ranges():
    frames = _random_frames(1000)
    frames[:, 3:] *= 3.0  # angles far outside the principal ranges
    back = matrices_to_frames(frame_to_matrix(frames))
    assert np.all((back[:, 3] > -180) & (back[:, 3] <= 180))
    assert np.all((back[:, 4] >= -90) & (back[:, 4] <= 90))
    assert np.all((back[:, 5] > -180) & (back[:, 5] <= 180))
    # the angles differ but the matrices are the same
    assert np.abs(frame_to_matrix(back) - frame_to_matrix(frames)).max() < 1e-9
    assert matrix_to_frame(frame_to_matrix((0, 0, 0, -180, 0, -180)))[3] == pytest.approx(180)


@pytest.mark.parametrize("b", [90.0, -90.0, 90 - 1e-7, -90 + 1e-7, 90 - 1e-4, 89.999999999])
def test_round_trip_near_gimbal_lock(b):
    for a, c in [(30.0, -50.0), (-170.0, 120.0), (0.0, 0.0), (180.0, 90.0)]:
        m = frame_to_matrix((1, 2, 3, a, b, c))
        back = matrix_to_frame(m)
        assert np.abs(frame_to_matrix(back) - m).max() < 1e-12
        assert abs(back[4] - b) < 1e-6


def test_gimbal_lock_puts_the_turn_into_a():
    m = frame_to_matrix((0, 0, 0, 20.0, 90.0, 50.0))  # at B = 90 only C - A counts
    back = matrix_to_frame(m)
    assert back[5] == 0.0
    assert back[3] == pytest.approx(-30.0, abs=1e-9)


def test_invert_and_compose():
    frames = _random_frames(50)
    mats = frame_to_matrix(frames)
    assert np.abs(invert(mats) @ mats - np.eye(4)).max() < 1e-12
    assert np.abs(np.linalg.inv(mats) - invert(frames)).max() < 1e-9
    ab = compose(frames[0], frames[1], Frame(1, 2, 3, 4, 5, 6))
    ref = mats[0] @ mats[1] @ _scipy_matrix(1, 2, 3, 4, 5, 6)
    assert np.abs(ab - ref).max() < 1e-9
