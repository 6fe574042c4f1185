"""The value written for a constant a recording bounds from below only (krlopt/calibrate/fit.py
one_sided, cap_prior): the description's own value clipped to the bound."""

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
