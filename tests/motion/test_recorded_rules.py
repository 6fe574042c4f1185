"""Motion rules from real KUKA recordings (domain.md section 10): the acceleration grows with
VEL % until a torque limit caps it, and ACC % is not linear in acceleration. Checked on a
synthetic description that carries section 10's KR 3 figures as data (no KR 3 robot model)."""

import dataclasses

import numpy as np
import pytest

from krlopt.motion.base import PtpSegment
from krlopt.motion.controller import ControllerMotion, MotionDataError, motion_parameters
from krlopt.robot.description import load_robot
from krlopt.robot.dynamics import build_dynamics

# section 10, rule 3: peak axis accelerations at ACC 100 % [deg/s^2], A1..A6
PEAK = {10: [637, 943, 818, 238, 385, 228], 50: [3719, 3173, 4708, 5376, 6455, 5650],
        100: [4834, 3254, 6196, 12955, 10450, 17305]}
# The law's constants, derived from PEAK: e = ln(a50 / a10) / ln 5, knee = 10 (a100 / a10)^(1/e),
# rounded as a description would carry them; the caps are the VEL 100 % peaks
EXPONENT = [1.10, 0.75, 1.09, 1.94, 1.75, 2.00]
KNEE = [63.5, 51.7, 64.4, 78.7, 65.8, 87.6]
# rule 4: ACC 10 % gives 10-11 % of the ACC-100 peak on A1-A3, 22-38 % on A4-A6: (ACC / 100)^p
# with p = ln(share) / ln(0.1) at the middle of each range (0.105 and 0.30)
ACC_EXPONENT = [0.98, 0.98, 0.98, 0.52, 0.52, 0.52]
SPEED = [530.0, 530.0, 530.0, 500.0, 560.0, 800.0]  # KR 3-like; A6 800 from rule 3's 2.50 s (below)
START = np.array([0.0, -120.0, 0.0, 0.0, 0.0, -85.0])


def _synthetic(law: bool = True):
    desc = load_robot()
    motion = {"jerk_deg_s3": [1e7] * 6, "setpoint_filter": "none", "setpoint_filter_s": 0.0,
              "apo_dis_ptp_deg": [90.0] * 6, "acceleration": "planning", "acc_torque_share": 0.5}
    if law:
        motion.update(vel_acceleration_knee_percent=KNEE, vel_acceleration_exponent=EXPONENT,
                      acc_percent_exponent=ACC_EXPONENT)
    out = dataclasses.replace(desc, speed_deg_s=np.array(SPEED),
                              planning_acceleration_deg_s2=np.array(PEAK[100], dtype=float),
                              raw={**desc.raw, "motion": motion})
    return build_dynamics(out, friction=False)


def _peak(dyn, axis: int, vel: float, acc: float = 100.0) -> float:
    end = START.copy()
    end[axis] += 100.0  # long enough for every axis to reach its cruise speed at VEL 100 %
    run = ControllerMotion().run(dyn, START, [PtpSegment(end, vel_percent=vel, acc_percent=acc)])
    return float(np.abs(run.qdd[:, axis]).max())


@pytest.fixture(scope="module")
def dyn():
    return _synthetic()


@pytest.mark.parametrize("vel", [10, 50, 100])
def test_peak_accelerations_follow_vel_as_recorded(dyn, vel):
    """The ratio of the peaks at VEL 10 / 50 / 100 % to the VEL-100 % peak, per axis, within 2 %
    (the law's rounded constants reproduce section 10 to 1.1 %; the caps are the table's)."""
    got = np.array([_peak(dyn, i, vel) for i in range(6)]) / PEAK[100]
    want = np.array(PEAK[vel]) / PEAK[100]
    assert got == pytest.approx(want, rel=0.02)


def test_the_wrist_keeps_its_acceleration_distance_the_arm_does_not(dyn):
    """On the wrist the acceleration grows about with VEL^2 (a constant acceleration distance)
    until the torque cap; a fixed acceleration (no law) gives the VEL-100 % peak at VEL 10 %."""
    distance = [(0.1 * SPEED[i]) ** 2 / _peak(dyn, i, 10) for i in range(6)]
    assert distance[5] == pytest.approx((0.5 * SPEED[5]) ** 2 / _peak(dyn, 5, 50), rel=0.02)
    assert (0.5 * SPEED[0]) ** 2 / _peak(dyn, 0, 50) > 3 * distance[0]  # A1: far from VEL^2
    fixed = _synthetic(law=False)
    assert _peak(fixed, 5, 10) == pytest.approx(PEAK[100][5], rel=1e-6)


def test_acc_percent_is_not_linear_in_acceleration(dyn):
    share = np.array([_peak(dyn, i, 100, acc=10) / _peak(dyn, i, 100) for i in range(6)])
    assert np.all((share[:3] >= 0.10) & (share[:3] <= 0.11))
    assert np.all((share[3:] >= 0.22) & (share[3:] <= 0.38))


def test_a6_170_deg_at_vel_10_takes_2_83_s_where_a_fixed_acceleration_gives_2_50_s(dyn):
    """Rule 3's slow move: A6 170 deg at VEL 10 %, override 85 %. The drive runs the plan /
    override (rule 1), so a plan at 100 % override of T takes T / 0.85. A fixed-acceleration
    trapezoid: 2.50 s; the controller: 2.83 s. The law gives 2.80-2.91 s, as the recorded
    VEL-10 % peak was taken at override 85 % or 100 % (not stated): within 0.1 s."""
    end = START + [0, 0, 0, 0, 0, 170.0]

    def recorded_duration(d):
        return ControllerMotion().run(d, START, [PtpSegment(end, vel_percent=10.0)]).duration_s / 0.85

    assert recorded_duration(_synthetic(law=False)) == pytest.approx(2.50, abs=0.02)
    assert recorded_duration(dyn) == pytest.approx(2.83, abs=0.1)


def test_the_law_at_vel_and_acc_100_changes_nothing():
    law, fixed = _synthetic(), _synthetic(law=False)
    end = START + [40.0, 20.0, -30.0, 60.0, 50.0, 90.0]
    a = ControllerMotion().run(law, START, [PtpSegment(end)])
    b = ControllerMotion().run(fixed, START, [PtpSegment(end)])
    assert np.array_equal(a.q, b.q) and a.duration_s == b.duration_s


@pytest.mark.parametrize(("changes", "says"), [
    ({"vel_acceleration_knee_percent": [120.0] * 6, "vel_acceleration_exponent": [2.0] * 6},
     r"vel_acceleration_knee_percent must be 6 values in \[0, 100\]"),
    ({"vel_acceleration_exponent": [2.0] * 6}, "vel_acceleration_exponent needs vel_acceleration_knee"),
    ({"vel_acceleration_knee_percent": [50.0] * 6}, "vel_acceleration_exponent is missing"),
    ({"acc_percent_exponent": [0.0] * 6}, "acc_percent_exponent must be 6 positive"),
])
def test_bad_law_data_is_an_error_naming_the_file_and_key(changes, says):
    desc = load_robot()
    bad = dataclasses.replace(desc, raw={**desc.raw, "motion": {**desc.raw["motion"], **changes}})
    with pytest.raises(MotionDataError, match=says) as err:
        motion_parameters(bad)
    assert str(desc.path) in str(err.value)
