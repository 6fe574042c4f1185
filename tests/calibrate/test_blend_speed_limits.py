"""[motion] blend_within_speed_limits: a superposed blend never commands an axis beyond its speed
limit (the next motion starts later where the summed speeds would exceed it). The figures are
physics (the axis speed limits of the description) and the synthetic robot's own durations. The
sample's calibration fits the quintic blend since the third wave; the rule is the superposition's,
so the runs here set ``blend = "superpose"`` on it (stop 21's sample overlay was a superposition)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tests.conftest import SAMPLES

from .conftest import POSES
from .test_predictions import via_programs

OVERLAY = SAMPLES / "traces" / "calibration" / "synthetic_robot.toml"


def _run(within: bool, program):
    from krlopt.motion.base import Approximation, PtpSegment
    from krlopt.motion.controller import ControllerMotion, motion_parameters
    from krlopt.robot.description import load_robot
    from krlopt.robot.dynamics import build_dynamics

    desc = load_robot(OVERLAY)  # the sample's calibration, its blend (the quintic) set to the superposition
    par = dataclasses.replace(motion_parameters(desc), blend="superpose", blend_within_speed_limits=within)
    a, b, via = program
    segments = [PtpSegment(via, approx=Approximation("cdis", 500.0)), PtpSegment(POSES[b])]
    return ControllerMotion(par).run(build_dynamics(desc), POSES[a], segments), desc


def _start_to_wrist():
    return next(p for p in via_programs() if p[:2] == ("START", "WRIST"))


def test_the_superposition_exceeds_the_wrist_speeds_without_the_rule_and_keeps_them_with_it():
    free, desc = _run(False, _start_to_wrist())
    limit = np.asarray(desc.speed_deg_s, float)
    assert np.any(np.abs(free.qd).max(axis=0) > limit * 1.02)  # what the controller would not do
    kept, _ = _run(True, _start_to_wrist())
    assert np.all(np.abs(kept.qd).max(axis=0) <= limit * (1 + 1e-6))
    assert kept.duration_s > free.duration_s  # the next motion starts later


def test_without_the_key_nothing_changes():
    from krlopt.motion.controller import motion_parameters
    from krlopt.robot.description import load_robot

    assert motion_parameters(load_robot("kr210-r2700-2")).blend_within_speed_limits is False
    program = next(p for p in via_programs() if p[:2] == ("START", "HOME"))  # within the limits anyway
    free, _ = _run(False, program)
    kept, _ = _run(True, program)
    assert kept.duration_s == free.duration_s and np.array_equal(kept.q, free.q)


def test_the_rule_brings_the_wrist_led_program_closer_to_the_robot():
    from tools.synthetic_robot import Move, SyntheticRobot

    a, b, via = _start_to_wrist()
    t_robot, _ = SyntheticRobot().program(POSES[a], [Move(via, blend=("cdis", 500.0)), Move(POSES[b])])
    free, _ = _run(False, _start_to_wrist())
    kept, _ = _run(True, _start_to_wrist())
    assert abs(kept.duration_s - t_robot) < abs(free.duration_s - t_robot) - 0.03, \
        (free.duration_s, kept.duration_s, t_robot)


def test_a_non_boolean_value_is_a_clear_error(tmp_path):
    from krlopt.motion.controller import MotionDataError, motion_parameters
    from krlopt.robot.description import load_robot

    path = tmp_path / "robot.toml"
    path.write_text('[overlay]\nbase = "kr210-r2700-2"\n[motion]\nblend_within_speed_limits = 1\n')
    with pytest.raises(MotionDataError, match="blend_within_speed_limits must be true or false"):
        motion_parameters(load_robot(path))
