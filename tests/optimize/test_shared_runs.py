"""The controller variants of one candidate share work (#25 item 6): run_and_evaluate_shared
must give, for every stored variant, exactly what an independent run gives (every array bit
for bit), and share the motion where two variants plan it alike."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from krlopt.motion.controller import ControllerMotion
from krlopt.motion.variants import stored_variants
from krlopt.optimize.evaluate import run_and_evaluate, run_and_evaluate_shared
from krlopt.optimize.executed import MoveSpec
from krlopt.robot.description import load_robot
from krlopt.robot.dynamics import build_dynamics
from tests.thesis import ADJUSTED, END, START

SPEC = MoveSpec()
PROGRAMS = {"original": SPEC.original(END), "thesis via": SPEC.rewritten(ADJUSTED, END),
            "slow via": SPEC.rewritten(ADJUSTED, END, 55.0, 70.0)}


@pytest.fixture(scope="module")
def cases():
    return [(v.name, build_dynamics(v.desc)) for v in stored_variants(load_robot(None))]


@pytest.mark.parametrize("program", sorted(PROGRAMS))
@pytest.mark.parametrize("step", [0.004, 0.008])
def test_shared_runs_equal_independent_runs_bit_for_bit(cases, program, step):
    model, memo = ControllerMotion(), {}
    segments = PROGRAMS[program]
    for name, dyn in cases:
        alone = run_and_evaluate(dyn, model, START, segments, None, step)
        shared = run_and_evaluate_shared(dyn, model, START, segments, memo, None, step)
        for field in ("t", "q", "qd", "qdd", "segment", "speed_limit_deg_s"):
            assert np.array_equal(getattr(alone.motion, field), getattr(shared.motion, field)), (name, field)
        assert alone.motion.duration_s == shared.motion.duration_s, name
        assert np.array_equal(alone.tau, shared.tau) and np.array_equal(alone.power, shared.power), name
        assert np.array_equal(alone.motion.info["acceleration_deg_s2"],
                              shared.motion.info["acceleration_deg_s2"]), name  # each variant's own
        assert alone.motion.info["switch_s"] == shared.motion.info["switch_s"], name


def test_variants_that_plan_alike_share_one_motion(cases):
    """At VEL/ACC 100 % the recorded VEL/ACC rules are the identity: that variant runs the
    default's motion; its friction equals the default's, so even the torques are one array."""
    model, memo = ControllerMotion(), {}
    by_name = dict(cases)
    segments = PROGRAMS["thesis via"]
    default = run_and_evaluate_shared(by_name["default"], model, START, segments, memo)
    recorded = run_and_evaluate_shared(by_name["recorded_vel_acc"], model, START, segments, memo)
    capped = run_and_evaluate_shared(by_name["torque_directional"], model, START, segments, memo)
    assert recorded.motion is default.motion
    assert capped.motion is not default.motion  # other accelerations, its own motion
    slow = PROGRAMS["slow via"]  # below the knee the rules bite: no sharing
    a = run_and_evaluate_shared(by_name["default"], model, START, slow, memo)
    b = run_and_evaluate_shared(by_name["recorded_vel_acc"], model, START, slow, memo)
    assert a.motion is not b.motion and a.motion.duration_s != b.motion.duration_s


def test_the_blend_starts_kinematics_equal_the_kinematics_module():
    """The C_DIS blend start's compiled TCP positions are the kinematics module's (to 1e-9 mm),
    with and without a tool, over random poses within the axis ranges."""
    from krlopt.motion.controller import _tcp_positions
    from krlopt.robot.kinematics import tcp_positions

    desc = load_robot(None)
    q = np.random.default_rng(3).uniform(desc.axis_min_deg, desc.axis_max_deg, (40, 6))
    tool = np.eye(4)
    tool[:3, :3] = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    tool[:3, 3] = [12.0, -40.0, 310.0]
    for t in (None, tool):
        assert np.abs(_tcp_positions(desc, q, t) - tcp_positions(desc, q, tool=t)).max() < 1e-9


def test_the_shared_search_finds_what_the_unshared_one_finds_and_it_holds_everywhere(monkeypatch):
    """The robust search over the set with the variants' shared work gives the via of the
    search that runs every variant on its own (the sharing is exact: the same via, the same
    energies, the same motions counted), and that via, simulated independently in each member
    variant on the fine grid, keeps the variant's 2 % budget and every limit and saves energy."""
    from krlopt.motion.variants import motion_variants
    from krlopt.optimize import executed
    from krlopt.optimize.evaluate import evaluate, motion_energy
    from krlopt.optimize.executed import ModelCase, optimize_executed, time_budget
    from krlopt.optimize.limits import first_breach, standard_limits

    desc, model = load_robot(None), ControllerMotion()
    cases = [ModelCase(v.name, build_dynamics(v.desc), model) for v in motion_variants(desc)]
    shared = optimize_executed(cases[0].dyn, model, START, END, SPEC, cases=cases)

    def alone(dyn, motion, start, segments, memo, tool=None, step=0.004):
        return run_and_evaluate(dyn, motion, start, segments, tool, step)

    monkeypatch.setattr(executed, "run_and_evaluate_shared", alone)
    unshared = optimize_executed(cases[0].dyn, model, START, END, SPEC, cases=cases)
    assert shared.status == unshared.status == "optimized"
    assert np.array_equal(shared.via_deg, unshared.via_deg)
    assert shared.evaluations == unshared.evaluations
    for a, b in zip(shared.variants, unshared.variants, strict=True):
        assert a["energy_optimized_j"] == pytest.approx(b["energy_optimized_j"], abs=1e-9)
        assert a["duration_after_s"] == pytest.approx(b["duration_after_s"], abs=1e-12)
    for case in cases:  # the written via in every member variant, run on its own
        before = evaluate(case.dyn, model.run(case.dyn, START, SPEC.original(END)))
        after = evaluate(case.dyn, model.run(case.dyn, START, SPEC.rewritten(shared.via_deg, END)))
        assert after.motion.duration_s <= time_budget(before.motion.duration_s) + 1e-6, case.name
        assert first_breach(after, standard_limits(case.dyn.desc)) is None, case.name
        assert motion_energy(after, "dc-bus") < motion_energy(before, "dc-bus"), case.name


@pytest.mark.parametrize("first, second", [
    ({"setpoint_filter": "moving_average_lag", "setpoint_filter_lag_s": 0.03},
     {"setpoint_filter": "moving_average_lag", "setpoint_filter_lag_s": 0.06}),
    ({}, {"blend": "quintic"})])
def test_a_variant_with_another_filter_lag_or_blend_runs_its_own_motion(first, second):
    """Calibrate's later [motion] keys (the cascade filter's lag, the quintic blend) change the
    run with the same accelerations: a variant that sets them must not share another's."""
    base = load_robot(None)
    one, two = (dataclasses.replace(base, raw={**base.raw, "motion": {**base.raw["motion"], **m}})
                for m in (first, second))
    model, memo = ControllerMotion(), {}
    segments = PROGRAMS["thesis via"]
    mine = run_and_evaluate_shared(build_dynamics(one), model, START, segments, memo)
    theirs = run_and_evaluate_shared(build_dynamics(two), model, START, segments, memo)
    alone = run_and_evaluate(build_dynamics(two), model, START, segments)
    assert theirs.motion is not mine.motion
    assert np.array_equal(theirs.motion.q, alone.motion.q)


def test_a_blended_end_shares_no_run_with_another_next_motion():
    """A blended end is timed until the next motion starts (krlopt.motion.timing): two programs
    alike but for the motion after the end must not share that time through the run memo. A1
    cruises at its limit when the blend starts; a next motion on in the same direction waits for
    the summed speeds (blend_within_speed_limits), one back does not."""
    from krlopt.motion.base import Approximation, NextMotion, PtpSegment

    desc = load_robot(None)
    desc = dataclasses.replace(desc, raw={**desc.raw, "motion": {**desc.raw["motion"],
                                                                   "blend_within_speed_limits": True}})
    dyn, model, memo = build_dynamics(desc), ControllerMotion(), {}
    start, end, onward, back = (np.array([a1, -90.0, 90.0, 0.0, 0.0, 0.0])
                                for a1 in (-170.0, 100.0, 180.0, 0.0))

    def program(nxt):
        into = NextMotion("next", PtpSegment(nxt))
        return [PtpSegment(end, approx=Approximation("cptp", 100.0), blend_into=into)]

    runs = [run_and_evaluate_shared(dyn, model, start, program(n), memo).motion for n in (onward, back)]
    alone = [run_and_evaluate(dyn, model, start, program(n)).motion for n in (onward, back)]
    assert [r.info["next_start_s"] for r in runs] == [a.info["next_start_s"] for a in alone]
    assert alone[0].info["next_start_s"] > alone[1].info["next_start_s"] + 0.05  # the delay is there


def test_the_compiled_path_limits_equal_numpys_bit_for_bit():
    """The synchronous PTP's path limits (a compiled loop since #25 item 6) are the quotients and
    minima numpy's expression gives, bit for bit, with and without the speed and jerk rows."""
    from krlopt.motion.controller import _path_limits

    rng = np.random.default_rng(7)
    for _ in range(200):
        dist = np.abs(rng.normal(0.0, 50.0, 6)) * (rng.random(6) > 0.3)
        moving = dist > 1e-12
        if not moving.any():
            continue
        amax, vmax, jerk = rng.uniform(10, 900, (6, 2)), rng.uniform(50, 400, 6), rng.uniform(1e3, 1e4, 6)
        rows = np.stack([amax[:, 0], amax[:, 1], vmax, jerk])[:, moving] / dist[moving]
        assert _path_limits(dist, moving, amax) == list(rows[:2].min(axis=1))
        assert _path_limits(dist, moving, amax, vmax, jerk) == list(rows.min(axis=1))
