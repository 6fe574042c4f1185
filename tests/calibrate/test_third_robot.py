"""#22 done-when on a THIRD robot krlopt does not know: the same simulator with the open constants
on the other side of the base description's estimates where the recording allows it. Its wrist
leads every recorded run (A4 250, A5 240 deg/s^2: both seen); its A6 cap (370) lies BELOW the
description's [planning] 400, where the first robot's (520) lies above; its main axes' share (0.50)
is bounded from below only, like the first robot's (an unseen share below the base's 0.4246 would
need a wrist slower than A5 ~140 deg/s^2 on this program's poses). Other constants changed too
(filter 100 + 40 ms, blend not before 0.40, rotors, jerk x 1.1, friction, noise, seed)."""

from __future__ import annotations

import re

import pytest

from .conftest import POSES, synthetic_robot_fixtures
from .test_predictions import assert_every_program_holds, errors, predictions_over_the_variants, via_programs

third_robot, third_overlay = synthetic_robot_fixtures(
    "third",
    share_main=0.50, share_wrist=0.55, cap_deg_s2=(240.0, 200.0, 280.0, 250.0, 240.0, 370.0),
    rotor_kgm2=(5.0, 3.0, 3.0, 0.3, 0.35, 0.08), jerk_scale=1.1, blend_not_before=0.40,
    filter_ma_s=0.10, filter_lag_s=0.04, coulomb_nm=(170.0, 160.0, 140.0, 40.0, 20.0, 15.0),
    viscous_nms=(60.0, 120.0, 50.0, 14.0, 6.0, 5.0), static_nm=(40.0, 50.0, 30.0, 12.0, 6.0, 5.0),
    angle_noise_deg=0.0025, torque_noise_nm=1.8, seed=31
)


def test_the_third_robot_is_found_where_its_recording_shows_it(third_robot, third_overlay):
    """Before the fit tried the other axis group leading and refined the close structures, this
    recording was fitted with A2/A3 leading at a 'seen' share 0.443 +- 3e-5 (A5 unseen) and a
    second-order filter: a local optimum five times the cost. Before the share's bound was taken
    on the fit's own robust cost, the bound (0.443) left HOME -> START 0.32 deg RMS off."""
    from scipy.stats import lognorm

    _, doc = third_overlay
    c = third_robot.c
    by_name = {x["name"]: x for x in doc["constants"]}
    assert doc["motion"]["blend"] == "quintic"
    assert doc["motion"]["setpoint_filter"] == "moving_average_lag"
    assert doc["motion"]["setpoint_filter_s"] == pytest.approx(c.filter_ma_s, rel=0.1)
    assert doc["motion"]["setpoint_filter_lag_s"] == pytest.approx(c.filter_lag_s, rel=0.15)
    assert doc["motion"]["blend_not_before"] == pytest.approx(c.blend_not_before, abs=0.01)
    for axis in (4, 5):
        cap = by_name[f"acceleration_cap_deg_s2[A{axis}]"]
        assert cap["sigma"] is not None and cap["value"] == pytest.approx(c.cap_deg_s2[axis - 1], rel=0.03)
    share = by_name["acc_torque_share"]
    assert share["sigma"] is None or share["sigma"] == float("inf")  # one-sided
    assert float(re.match(r"at least (\d\.\d+):", share["note"]).group(1)) < c.share_main
    a6 = by_name["acceleration_cap_deg_s2[A6]"]
    bound = float(a6["note"].split("at least ")[1].split(",")[0])
    assert a6["sigma"] is None and bound <= c.cap_deg_s2[5]
    # the median above the bound of the description's estimate ([planning] 400 scaled as the seen
    # A4, A5 compare with theirs, 260), log-normal with [calibration_prior] sigma 0.1
    scale = (by_name["acceleration_cap_deg_s2[A4]"]["value"] / 260.0
             * by_name["acceleration_cap_deg_s2[A5]"]["value"] / 260.0) ** 0.5
    prior = lognorm(s=0.1, scale=400.0 * scale)
    assert prior.sf(a6["value"]) == pytest.approx(0.5 * prior.sf(bound), rel=0.01)
    for run in doc["residuals"]:
        assert run["rms_deg"] < 0.03 and abs(run["duration_model_s"] - run["duration_measured_s"]) < 0.01


def _with_share(overlay, share, tmp_path):
    text = re.sub(r"^acc_torque_share = .*$", f"acc_torque_share = {share}",
                  overlay.read_text(encoding="utf-8"), count=1, flags=re.M)
    out = tmp_path / "robot_share.toml"
    out.write_text(text, encoding="utf-8")
    return out


def test_with_the_robots_share_all_eight_hold_on_the_third_robot(third_robot, third_overlay, tmp_path):
    """With the share at the robot's 0.50 (inside the reported 'at least') all eight hold with the
    A6 cap as written, within 0.025 s and 2 %: WRIST->HOME, the one A6 leads, is the largest, -0.023
    s with 388 (the estimate's median above the bound; the robot's 370), -0.014 s with the estimate
    377 itself. Everything else the recording shows is right."""
    overlay = _with_share(third_overlay[0], third_robot.c.share_main, tmp_path)
    for name, dt, _, de in errors(third_robot, overlay, via_programs()):
        assert abs(dt) <= 0.025 and abs(de) <= 0.02, (name, dt, de)


def test_the_variant_set_spans_the_third_robot_on_all_eight(third_robot, third_overlay):
    from tools.synthetic_robot import Move

    overlay, doc = third_overlay
    kept = {v["name"] for v in doc["variants"] if v["verdict"] == "kept"}
    assert {"open_acc_torque_share", "bound_cap_A6", "open_cap_A6"} <= kept
    for a, b, via in via_programs():
        t_robot, e_robot = third_robot.program(POSES[a], [Move(via, blend=("cdis", 500.0)), Move(POSES[b])])
        times, energies = zip(*predictions_over_the_variants(overlay, POSES[a], via, POSES[b]).values(),
                              strict=True)
        allowed = max(0.03, 0.02 * t_robot)
        assert min(times) - allowed <= t_robot <= max(times) + allowed, (a, b, times, t_robot)
        assert 0.95 * min(energies) <= e_robot <= 1.05 * max(energies), (a, b, energies, e_robot)


def test_eight_unseen_via_programs_hold_on_the_third_robot(third_robot, third_overlay):
    """The done-when on the description as written: the share, at least 0.449 (the robot's 0.50), is
    written as the median of the base's prior above that bound (0.505), A6 (at least 350, the
    robot's 370) as its estimate's (388). Written at the bound the share gave 3 of 8 (stop 23's
    strict xfail): START->HOME +0.059 s, HOME->START -16 %, P1->HOME +0.050 s, P1->START +0.051 s,
    WRIST->HOME +0.044 s."""
    rows = errors(third_robot, third_overlay[0], via_programs())
    assert_every_program_holds(rows)
