"""The value written for a constant a recording bounds from below only (krlopt/calibrate/fit.py
one_sided, truncated_median, prior_sigma, cap_prior): the median above the bound of a log-normal
prior about the description's own value, its spread the description's [calibration_prior]; without
a spread, the description's value clipped to the bound."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest


def test_the_descriptions_value_is_written_where_it_lies_above_the_bound():
    from krlopt.calibrate.fit import one_sided

    value, note = one_sided(0.6, 0.52, 0.52, "at least 0.520", "{:.3f}")
    assert value == 0.6 and "written 0.600, the description's value" in note


def test_the_bound_is_written_where_the_descriptions_value_lies_below_it():
    from krlopt.calibrate.fit import one_sided

    assert one_sided(0.4246, 0.522, 0.522, "", "{:.3f}")[0] == 0.522
    assert one_sided(None, 442.0, 442.0, "", "{:.1f}")[0] == 442.0  # no estimate: the bound
    assert one_sided(float("inf"), 442.0, 442.0, "", "{:.1f}")[0] == 442.0  # "no cap" is no estimate


def test_without_a_bound_the_descriptions_value_else_the_fallback():
    from krlopt.calibrate.fit import one_sided

    assert one_sided(0.4246, None, 0.7, "", "{:.3f}")[0] == 0.4246
    assert one_sided(None, None, 0.7, "", "{:.3f}")[0] == 0.7


def test_a_caps_estimate_is_the_motion_cap_else_the_planning_acceleration():
    from krlopt.calibrate.fit import cap_prior
    from krlopt.motion.controller import motion_parameters
    from krlopt.robot.description import load_robot

    desc = load_robot("kr210-r2700-2")
    par = motion_parameters(desc)
    assert par.acceleration_cap_deg_s2 is None or not np.isfinite(par.acceleration_cap_deg_s2[5])
    assert cap_prior(desc, par, 5) == pytest.approx(desc.planning_acceleration_deg_s2[5])
    capped = dataclasses.replace(par, acceleration_cap_deg_s2=np.array([np.inf] * 5 + [480.0]))
    assert cap_prior(desc, capped, 5) == 480.0


def test_an_unseen_caps_estimate_scales_as_the_seen_caps_of_its_group_compare_with_theirs():
    from krlopt.calibrate.fit import cap_prior
    from krlopt.motion.controller import motion_parameters
    from krlopt.robot.description import load_robot

    desc = load_robot("kr210-r2700-2")  # [planning] A4-A6: 260, 260, 400
    par = motion_parameters(desc)
    # seen 1.44 x and 1.0 x their estimates: the geometric mean 1.2
    assert cap_prior(desc, par, 5, {3: 260.0 * 1.44, 4: 260.0}) == pytest.approx(480.0)
    assert cap_prior(desc, par, 5, {}) == pytest.approx(400.0)  # none seen: the estimate itself


def test_the_truncated_median_halves_the_priors_mass_above_the_bound():
    """Checked against scipy's log-normal: P(X > m) = P(X > bound) / 2."""
    from scipy.stats import lognorm

    from krlopt.calibrate.fit import truncated_median

    for center, sigma, bound in [(0.4246, 0.2, 0.522), (0.4246, 0.2, 0.449), (400.0, 0.1, 350.0),
                                 (0.4246, 0.05, 0.9)]:  # the last far in the tail (z = 15)
        m = truncated_median(center, sigma, bound)
        prior = lognorm(s=sigma, scale=center)
        assert m > bound and prior.sf(m) == pytest.approx(0.5 * prior.sf(bound), rel=1e-6)
    # a bound far below the prior's median: the median itself; a tiny spread: max(center, bound)
    assert truncated_median(400.0, 0.1, 100.0) == pytest.approx(400.0, rel=1e-9)
    assert truncated_median(0.4246, 1e-4, 0.522) == pytest.approx(0.522, rel=1e-3)
    assert truncated_median(0.4246, 1e-4, 0.3) == pytest.approx(0.4246, rel=1e-6)


def test_with_a_stated_spread_the_median_above_the_bound_is_written():
    from krlopt.calibrate.fit import one_sided, truncated_median

    value, note = one_sided(0.4246, 0.522, 0.522, "at least 0.522", "{:.4g}", log_sigma=0.2)
    assert value == truncated_median(0.4246, 0.2, 0.522) and 0.522 < value < 0.6
    assert "median" in note and "[calibration_prior]" in note and "bound_... and open_..." in note
    # no estimate ("no cap" is none): the bound, whatever the spread
    assert one_sided(float("inf"), 442.0, 442.0, "", "{:.1f}", log_sigma=0.1)[0] == 442.0


def test_the_spread_is_the_descriptions_data(tmp_path):
    """The built-in description states both spreads; an overlay may state its own; a nonsense
    value is an error naming the file."""
    from krlopt.calibrate.fit import prior_sigma
    from krlopt.errors import RobotError
    from krlopt.robot.description import load_robot

    desc = load_robot("kr210-r2700-2")
    assert prior_sigma(desc, "acc_torque_share_log_sigma") == 0.2
    assert prior_sigma(desc, "acceleration_cap_log_sigma") == 0.1
    assert prior_sigma(desc, "no_such_key") is None
    head = '[overlay]\nbase = "kr210-r2700-2"\n[calibration_prior]\n'
    mine = tmp_path / "mine.toml"
    mine.write_text(head + "acc_torque_share_log_sigma = 0.3\n", encoding="utf-8")
    over = load_robot(mine)
    assert prior_sigma(over, "acc_torque_share_log_sigma") == 0.3
    assert prior_sigma(over, "acceleration_cap_log_sigma") == 0.1  # merged from the base
    bad = tmp_path / "bad.toml"
    bad.write_text(head + "acc_torque_share_log_sigma = -1\n", encoding="utf-8")
    with pytest.raises(RobotError, match="bad.toml.*acc_torque_share_log_sigma"):
        prior_sigma(load_robot(bad), "acc_torque_share_log_sigma")
