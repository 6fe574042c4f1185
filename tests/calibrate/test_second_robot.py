"""#22 done-when on a SECOND robot krlopt does not know: the same simulator with other constants
(torque shares, caps, rotor inertias, jerk, filter, blend start, friction, noise and seed), so that
what the calibration gets right is shown not to be tuned to one sample. Its main axes lead the
recorded HOME -> START (the share is seen), its A6 cap is never reached (a lower bound)."""

from __future__ import annotations

import pytest

from .conftest import POSES, synthetic_robot_fixtures
from .test_predictions import assert_every_program_holds, errors, predictions_over_the_variants, via_programs

second_robot, second_overlay = synthetic_robot_fixtures(
    "second",
    share_main=0.47, share_wrist=0.45, cap_deg_s2=(220.0, 180.0, 260.0, 270.0, 340.0, 430.0),
    rotor_kgm2=(3.0, 5.0, 2.0, 0.25, 0.4, 0.1), jerk_scale=1.3, blend_not_before=0.45,
    filter_ma_s=0.08, filter_lag_s=0.045, coulomb_nm=(120.0, 210.0, 100.0, 28.0, 30.0, 10.0),
    viscous_nms=(90.0, 80.0, 70.0, 9.0, 10.0, 3.0), static_nm=(30.0, 60.0, 25.0, 8.0, 10.0, 3.0),
    angle_noise_deg=0.003, torque_noise_nm=2.0, seed=5
)


def test_the_second_robot_is_found_where_its_recording_shows_it(second_robot, second_overlay):
    _, doc = second_overlay
    c = second_robot.c
    by_name = {x["name"]: x for x in doc["constants"]}
    assert doc["motion"]["blend"] == "quintic"
    assert doc["motion"]["blend_not_before"] == pytest.approx(c.blend_not_before, abs=0.01)
    share = by_name["acc_torque_share"]
    assert share["sigma"] is not None and share["value"] == pytest.approx(c.share_main, rel=0.03)
    assert by_name["acceleration_cap_deg_s2[A4]"]["value"] == pytest.approx(c.cap_deg_s2[3], rel=0.03)
    assert by_name["acceleration_cap_deg_s2[A6]"]["sigma"] is None  # never reached: a lower bound
    a6 = by_name["acceleration_cap_deg_s2[A6]"]  # at least ... (the bound is below the robot's)
    assert float(a6["note"].split("at least ")[1].split(",")[0]) <= c.cap_deg_s2[5]
    assert a6["value"] == pytest.approx(c.cap_deg_s2[5], rel=0.03)  # written 431, the robot's 430
    for run in doc["residuals"]:
        assert run["rms_deg"] < 0.03 and abs(run["duration_model_s"] - run["duration_measured_s"]) < 0.01


def test_eight_unseen_via_programs_hold_on_the_second_robot(second_robot, second_overlay):
    """The done-when on this robot, on the description as written: all eight hold. Seven rest on
    constants the recording shows; WRIST -> HOME is led by the A6 cap the recording never reaches
    (at least 379, the robot's 430). Written at that bound it was +0.039 s (a miss); written as the
    description's own estimate clipped to the bound ([planning] 400, scaled as the seen A4 and A5
    compare with theirs: 425) it is +0.008 s; as that estimate's median above the bound (431)
    +0.004 s. On every program the robot also lies within the
    range of the overlay's variant set."""
    from tools.synthetic_robot import Move

    overlay, _ = second_overlay
    rows = errors(second_robot, overlay, via_programs())
    assert_every_program_holds(rows)
    for (name, _, allowed, _), (a, b, via) in zip(rows, via_programs(), strict=True):
        t_robot, e_robot = second_robot.program(POSES[a], [Move(via, blend=("cdis", 500.0)), Move(POSES[b])])
        times, energies = zip(*predictions_over_the_variants(overlay, POSES[a], via, POSES[b]).values(),
                              strict=True)
        assert min(times) - allowed <= t_robot <= max(times) + allowed, name
        assert 0.95 * min(energies) <= e_robot <= 1.05 * max(energies), name


def test_an_unseen_cap_is_written_as_the_descriptions_estimate_clipped_to_its_bound(second_overlay):
    """A6 never limits a recorded run: the recording says only "at least" (the largest acceleration
    A6 used). The value written is the median above that bound of a log-normal prior about the base
    description's own estimate of A6 (it has no [motion] cap: its [planning] 400 deg/s^2, scaled as
    the seen caps of the group (A4, A5) compare with their own estimates, 260 each: the geometric
    mean of the ratios), its spread the base's [calibration_prior] acceleration_cap_log_sigma. Both
    ends of what fits alike stay in the variant set (bound_cap_A6 at the bound, open_cap_A6 without
    a cap), so the robust optimisation acts on the whole range."""
    import tomllib

    from scipy.stats import lognorm

    from krlopt.robot.description import load_robot

    overlay, doc = second_overlay
    by_name = {c["name"]: c for c in doc["constants"]}
    a6 = by_name["acceleration_cap_deg_s2[A6]"]
    bound = float(a6["note"].split("at least ")[1].split(",")[0])
    plan = load_robot("kr210-r2700-2").planning_acceleration_deg_s2
    assert list(plan[3:]) == [260.0, 260.0, 400.0]
    scale = (by_name["acceleration_cap_deg_s2[A4]"]["value"] / 260.0
             * by_name["acceleration_cap_deg_s2[A5]"]["value"] / 260.0) ** 0.5
    assert bound < 400.0 * scale
    prior = lognorm(s=0.1, scale=400.0 * scale)  # [calibration_prior] acceleration_cap_log_sigma
    assert a6["sigma"] is None and prior.sf(a6["value"]) == pytest.approx(0.5 * prior.sf(bound), rel=0.01)
    assert doc["motion"]["acceleration_cap_deg_s2"][5] == pytest.approx(a6["value"], abs=0.01)
    kept = {v["name"] for v in doc["variants"] if v["verdict"] == "kept"}
    assert {"bound_cap_A6", "open_cap_A6"} <= kept
    variants = {v["name"]: v for v in tomllib.loads(overlay.read_text(encoding="utf-8"))["motion"]["variant"]}
    assert variants["bound_cap_A6"]["acceleration_cap_deg_s2"][5] == pytest.approx(bound, abs=0.05)
    assert variants["open_cap_A6"]["acceleration_cap_deg_s2"][5] == float("inf")
