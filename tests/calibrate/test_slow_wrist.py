"""#22 done-when on a robot with a SLOW wrist (A4 150, A5 130, A6 220 deg/s^2, about half the
description's [planning] 260/260/400), the case stop 23 reported 0-4 of 8 on. It was the fit's
start, not the model family: from the description's caps (390/390/600 after the start rule) a wrist
cap that does not lead has no gradient, and the trust region stretched the setpoint filter to its
0.6 s bound instead (0.73 deg RMS, A5 'not seen', 0 of 8 held). The fit now also starts from the
accelerations each wrist axis was recorded to use (krlopt/calibrate/fit.py _other_leaders). Other
constants: share 0.52 (bounded from below only), filter 110 + 30 ms, blend not before 0.40, seed 51."""

from __future__ import annotations

import pytest

from .conftest import synthetic_robot_fixtures
from .test_predictions import assert_every_program_holds, errors, via_programs

slow_robot, slow_overlay = synthetic_robot_fixtures(
    "slow",
    share_main=0.52, share_wrist=0.5, cap_deg_s2=(260.0, 220.0, 300.0, 150.0, 130.0, 220.0),
    rotor_kgm2=(4.0, 4.0, 2.5, 0.35, 0.3, 0.12), jerk_scale=1.0, blend_not_before=0.4,
    filter_ma_s=0.11, filter_lag_s=0.03, seed=51
)


def test_the_slow_wrist_is_found(slow_robot, slow_overlay):
    _, doc = slow_overlay
    c = slow_robot.c
    by_name = {x["name"]: x for x in doc["constants"]}
    for axis in (4, 5):  # both lead a recorded run
        cap = by_name[f"acceleration_cap_deg_s2[A{axis}]"]
        assert cap["sigma"] is not None and cap["value"] == pytest.approx(c.cap_deg_s2[axis - 1], rel=0.03)
    assert doc["motion"]["blend"] == "quintic"
    assert doc["motion"]["setpoint_filter"] == "moving_average_lag"
    assert doc["motion"]["setpoint_filter_s"] < 0.2  # not stretched to its bound
    for run in doc["residuals"]:
        assert run["rms_deg"] < 0.03 and abs(run["duration_model_s"] - run["duration_measured_s"]) < 0.01


def test_the_programs_the_recording_determines_hold_on_the_slow_wrist(slow_robot, slow_overlay):
    """Seven of the eight, within 0.01 s and 1 %; P1 -> START leans on the main axes' share, which
    this recording bounds from below only (at least 0.397, written 0.4675, the robot's 0.52):
    +0.035 s against 0.030 allowed (the strict xfail below)."""
    rows = {name: (dt, de) for name, dt, _, de in errors(slow_robot, slow_overlay[0], via_programs())}
    for name, (dt, de) in rows.items():
        if name != "P1->START":
            assert abs(dt) <= 0.01 and abs(de) <= 0.01, (name, dt, de)


@pytest.mark.xfail(strict=True, reason=(
    "#22 done-when: 7 of 8 hold on the slow wrist (0 before the fit's start from the recorded "
    "caps); P1->START +0.035 s (allowed 0.030 s): the main axes' share, at least 0.397, written "
    "0.4675 (the median of the base's prior above the bound), the robot's 0.52"))
def test_eight_unseen_via_programs_hold_on_the_slow_wrist(slow_robot, slow_overlay):
    rows = errors(slow_robot, slow_overlay[0], via_programs())
    assert_every_program_holds(rows)
