"""#22 done-when on a FOURTH robot, the HOLD-OUT of the rule for one-sided constants: its constants
were fixed before that rule (the median of the description's prior above the bound,
[calibration_prior]) was chosen on robots 1-3, and it was not used to choose it. Its main axes'
share (0.60) lies far above what the recording bounds it by (at least 0.497: 1.21 x, robots 1 and 3
1.07 and 1.11 x), its A6 cap (470) between the description's estimates; its wrist leads every run.
Other constants: caps 280/230/320/300/280, rotors, jerk x 0.9, filter 90 + 35 ms, blend not before
0.42, friction, noise, seed 44."""

from __future__ import annotations

import pytest

from .conftest import POSES, synthetic_robot_fixtures
from .test_predictions import assert_every_program_holds, errors, predictions_over_the_variants, via_programs

fourth_robot, fourth_overlay = synthetic_robot_fixtures(
    "fourth",
    share_main=0.60, share_wrist=0.52, cap_deg_s2=(280.0, 230.0, 320.0, 300.0, 280.0, 470.0),
    rotor_kgm2=(3.5, 4.5, 2.0, 0.3, 0.25, 0.1), jerk_scale=0.9, blend_not_before=0.42,
    filter_ma_s=0.09, filter_lag_s=0.035, coulomb_nm=(140.0, 200.0, 110.0, 36.0, 22.0, 12.0),
    viscous_nms=(80.0, 95.0, 55.0, 12.0, 7.0, 4.0), static_nm=(35.0, 45.0, 30.0, 9.0, 7.0, 3.0),
    angle_noise_deg=0.002, torque_noise_nm=1.6, seed=44
)


def test_the_variant_set_spans_the_fourth_robot_on_all_eight(fourth_robot, fourth_overlay):
    """Where the value written misses, the range krlopt's robust optimisation acts on (the
    calibrated model, bound_ and open_ of the share and of the A6 cap) still holds the robot."""
    from tools.synthetic_robot import Move

    overlay, doc = fourth_overlay
    kept = {v["name"] for v in doc["variants"] if v["verdict"] == "kept"}
    assert {"bound_acc_torque_share", "open_acc_torque_share", "bound_cap_A6", "open_cap_A6"} <= kept
    for a, b, via in via_programs():
        t_robot, e_robot = fourth_robot.program(POSES[a], [Move(via, blend=("cdis", 500.0)), Move(POSES[b])])
        times, energies = zip(*predictions_over_the_variants(overlay, POSES[a], via, POSES[b]).values(),
                              strict=True)
        allowed = max(0.03, 0.02 * t_robot)
        assert min(times) - allowed <= t_robot <= max(times) + allowed, (a, b, times, t_robot)
        assert 0.95 * min(energies) <= e_robot <= 1.05 * max(energies), (a, b, energies, e_robot)


@pytest.mark.xfail(strict=True, reason=(
    "#22 done-when on the hold-out: 5 of 8 hold (4 with the share written at its bound, stop 23's "
    "rule). The share, at least 0.497, is written 0.544 (the median of the base's prior above the "
    "bound), the robot's 0.60: START->HOME +0.038 s / -7.7 %, HOME->START -7.8 %, P1->START +0.040 s. "
    "All eight hold for a share 0.57-0.63; no spread of the prior gives that here and 0.55-0.57 on "
    "robot 1 (0.28 in log at least here, 0.21 at most there)"))
def test_eight_unseen_via_programs_hold_on_the_fourth_robot(fourth_robot, fourth_overlay):
    rows = errors(fourth_robot, fourth_overlay[0], via_programs())
    assert_every_program_holds(rows)
