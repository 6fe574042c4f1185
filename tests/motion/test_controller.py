"""The controller's executed motion (krlopt/motion/controller.py): ruckig profiles evaluated
exactly, physics invariants, the blend rules, and the thesis calibration and validation."""

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest
import ruckig
from click.testing import CliRunner
from scipy.optimize import brentq

from krlopt.cli import cli
from krlopt.motion.base import Approximation, PtpSegment
from krlopt.motion.controller import (
    ControllerMotion,
    _plan_arrays,
    _Setpoint,
    _with_rest,
    motion_parameters,
    power_timed_duration,
)
from krlopt.motion.simulate import simulate
from krlopt.robot.dynamics import build_dynamics
from krlopt.robot.kinematics import tcp_positions
from tests.thesis import ADJUSTED, START
from tests.thesis import END as HOME

VIA_PROGRAM = [PtpSegment(ADJUSTED, approx=Approximation("cdis", 500.0)), PtpSegment(HOME)]


@pytest.fixture(scope="module")
def dyn():
    return build_dynamics(friction=False)  # the rigid figures of the first wave and the README


@pytest.fixture(scope="module")
def model(dyn):
    return ControllerMotion.from_description(dyn.desc)


def _plan(current_v, target, vmax=100.0):
    gen, inp, traj = ruckig.Ruckig(6), ruckig.InputParameter(6), ruckig.Trajectory(6)
    inp.current_position = [0.0, 1.0, -2.0, 0.0, 3.0, 0.0]
    inp.current_velocity = current_v
    inp.current_acceleration = [0.0, 20.0, 0.0, -10.0, 0.0, 0.0]
    inp.target_position = target
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [vmax] * 6, [300.0] * 6, [4000.0] * 6
    inp.synchronization = ruckig.Synchronization.Phase
    assert gen.calculate(inp, traj) in (ruckig.Result.Working, ruckig.Result.Finished)
    return traj


@pytest.mark.parametrize("v0", [[0.0] * 6, [150.0, 10.0, 0.0, -120.0, 0.0, 5.0]])  # the 2nd brakes first
def test_piecewise_evaluation_is_ruckigs_trajectory(v0):
    target = [30.0, -20.0, 5.0, 60.0, 3.0, -1.0]
    traj = _plan(v0, target)
    sp = _Setpoint(_with_rest(_plan_arrays(traj), traj.duration, target))
    t = np.linspace(0.0, traj.duration, 97)
    q, qd, qdd = sp.at(t)
    ref = np.array([np.concatenate(traj.at_time(x)) for x in t])
    assert np.allclose(q, ref[:, :6], atol=1e-9)
    assert np.allclose(qd, ref[:, 6:12], atol=1e-7)
    assert np.allclose(qdd, ref[:, 12:], atol=1e-5)
    later = sp.at(np.array([traj.duration + 1.0]))
    assert np.allclose(later[0], target) and np.allclose(later[1], 0.0)


def test_integral_of_the_setpoint_matches_quadrature():
    target = [30.0, -20.0, 5.0, 60.0, 3.0, -1.0]
    traj = _plan([0.0] * 6, target)
    sp = _Setpoint(_with_rest(_plan_arrays(traj), traj.duration, target))
    t = np.linspace(0.0, traj.duration + 0.3, 20001)
    q, _, _, big = sp.at(t, integral=True)
    trapz = np.concatenate((np.zeros((1, 6)), np.cumsum((q[1:] + q[:-1]) / 2 * np.diff(t)[:, None], axis=0)))
    assert np.allclose(big, trapz, atol=1e-6)


def test_filter_is_a_moving_average_of_the_setpoints():
    target = np.array([30.0, -20.0, 5.0, 60.0, 3.0, -1.0])
    traj = _plan([0.0] * 6, target)
    sp = _Setpoint(_with_rest(_plan_arrays(traj), traj.duration, target))
    start = np.array([0.0, 1.0, -2.0, 0.0, 3.0, 0.0])
    window, h = 0.2, 1e-4
    t = np.linspace(0.0, traj.duration + window, 41)
    q, qd, qdd = sp.filtered(t, window, start)
    for k, x in enumerate(t):  # the mean of the raw setpoints over [x - window, x] (rest before 0)
        tau = np.arange(x - window + h / 2, x, h)
        raw = np.where((tau >= 0)[:, None], sp.at(np.maximum(tau, 0.0))[0], start)
        assert np.allclose(q[k], raw.mean(axis=0), atol=1e-6)
    assert np.allclose(np.gradient(q, t, axis=0)[2:-2], qd[2:-2], atol=0.5)
    assert np.allclose(np.gradient(qd, t, axis=0)[2:-2], qdd[2:-2], atol=6.0)


def test_rest_to_rest_invariants(dyn, model):
    par = model.params
    run = model.run(dyn, START, [PtpSegment(HOME)])
    assert np.allclose(run.q[0], START) and np.allclose(run.q[-1], HOME, atol=1e-9)
    assert np.abs(run.qd[[0, -1]]).max() < 1e-9 and np.abs(run.qdd[[0, -1]]).max() < 1e-6
    assert run.duration_s == pytest.approx(run.info["planned_end_s"] + par.setpoint_filter_s)
    assert run.t[-1] == pytest.approx(run.duration_s) and run.energy_dt_s == run.step_s
    # a moving average keeps the planned bounds: speed x VEL, allowed acceleration
    assert np.all(np.abs(run.qd) <= par.speed_deg_s + 1e-9)
    assert np.all(np.abs(run.qdd) <= run.info["acceleration_deg_s2"][0] + 1e-6)
    # the filtered speed is the derivative of the filtered position
    assert np.allclose(np.gradient(run.q, run.t, axis=0)[1:-1], run.qd[1:-1], atol=0.2)


def test_directional_accelerations_by_hand(dyn, model):
    """acceleration = "torque_directional": speeding up against the holding torque at the start
    point, braking with it at the end point, computed here from Pinocchio directly."""
    import pinocchio as pin

    par = dataclasses.replace(model.params, acceleration="torque_directional")
    directional = ControllerMotion(par)
    points = np.vstack((START, HOME))
    acc = directional.accelerations(dyn, points, [100.0], par)[0]  # (6, 2)
    d = np.sign(HOME - START)
    top = par.acc_torque_share * par.torque_nm
    for k, q in ((0, START), (1, HOME)):
        hold = dyn.gravity(np.radians(q)[None, :])[0]
        theta = np.radians(dyn.desc.offset_deg) + dyn.desc.sign * np.radians(q)
        inertia = np.diag(pin.crba(dyn.model, dyn.model.createData(), theta))
        avail = top - d * hold if k == 0 else top + d * hold
        assert np.allclose(acc[:, k], np.degrees(np.maximum(avail, 0.1 * top) / inertia), rtol=1e-9)
    # the thesis move lifts the arm: A2 brakes harder than it can speed up
    assert acc[1, 1] > acc[1, 0]
    # and the profile keeps each phase's limit on every axis
    run = directional.run(dyn, START, [PtpSegment(HOME)])
    along = run.qdd * d
    assert np.all(along <= acc[:, 0] + 1e-6) and np.all(-along <= acc[:, 1] + 1e-6)
    # the symmetric model's two phases are one value
    sym = model.accelerations(dyn, points, [100.0], model.params)[0]
    assert np.array_equal(sym[:, 0], sym[:, 1])


def test_synchronous_ptp_is_a_straight_line_in_joint_space(dyn, model):
    run = model.run(dyn, START, [PtpSegment(HOME)])
    s = (run.q - START) / (HOME - START)  # every axis at the same share of its way
    assert np.allclose(s, s[:, :1], atol=1e-9)


def test_work_energy_without_compensation(dyn):
    """Rest to rest without weight compensation: the net work is the change of potential energy."""
    bare = build_dynamics(compensation=False, friction=False)  # friction dissipates: not conservative
    model = ControllerMotion.from_description(bare.desc)
    sim = simulate(bare, START, HOME, ADJUSTED, step=0.001, motion=model)
    pe = bare.potential_energy(np.radians(np.array([START, HOME])))
    assert sim.energies["regen"] == pytest.approx(pe[1] - pe[0], rel=2e-3)


def test_slower_vel_and_acc_take_longer(dyn, model):
    base = model.run(dyn, START, [PtpSegment(HOME)]).duration_s
    assert model.run(dyn, START, [PtpSegment(HOME, vel_percent=30.0)]).duration_s > base + 0.3
    assert model.run(dyn, START, [PtpSegment(HOME, acc_percent=30.0)]).duration_s > base + 0.2


def test_exact_stop_is_two_motions_and_blending_is_faster(dyn, model):
    stop = model.run(dyn, START, [PtpSegment(ADJUSTED), PtpSegment(HOME)])
    assert stop.duration_s == pytest.approx(sum(stop.info["plan_s"]) + model.params.setpoint_filter_s)
    blend = model.run(dyn, START, VIA_PROGRAM)
    assert blend.duration_s < stop.duration_s - 0.2
    assert set(np.unique(blend.segment)) == {0, 1}


def test_cdis_switch_at_500_mm_but_not_before_half(dyn, model):
    run = model.run(dyn, START, VIA_PROGRAM)
    ts, plan1 = run.info["switch_s"][0], run.info["plan_s"][0]
    assert ts >= 0.5 * plan1 - 1e-12
    # the planned setpoint of segment 1 (synchronous: a straight line in joint space) at ts
    first = model.run(dyn, START, [PtpSegment(ADJUSTED)])
    k = np.searchsorted(first.t, ts + model.params.setpoint_filter_s / 2)  # filter delay T/2 at a ramp
    tcp = tcp_positions(dyn.desc, np.array([first.q[k], ADJUSTED]))
    # the thesis cell: at half the motion the TCP is still a little over 500 mm from the via
    assert np.linalg.norm(tcp[0] - tcp[1]) == pytest.approx(500.0, abs=40.0)
    # a large distance switches at the half exactly; a tiny one only near the end
    def cdis(mm):
        via = PtpSegment(ADJUSTED, approx=Approximation("cdis", mm))
        return model.run(dyn, START, [via, PtpSegment(HOME)])

    early = cdis(5000.0)
    assert early.info["switch_s"][0] == pytest.approx(0.5 * plan1)
    late = cdis(1.0)
    assert late.info["switch_s"][0] > 0.95 * plan1 and late.duration_s > run.duration_s


def test_cptp_uses_the_leading_axis(dyn, model):
    par = model.params
    segs = [PtpSegment(ADJUSTED, approx=Approximation("cptp", 20.0)), PtpSegment(HOME)]
    run = model.run(dyn, START, segs)
    ts = run.info["switch_s"][0]
    first = model.run(dyn, START, [PtpSegment(ADJUSTED)])
    # 20 % of 90 deg = 18 deg to go on the leading axis (A4, 60 deg at 179 deg/s: the longest)
    lead = int(np.argmax(np.abs(ADJUSTED - START) / par.speed_deg_s))
    planned = first.q[np.searchsorted(first.t, ts + par.setpoint_filter_s / 2)]
    assert abs(planned[lead] - ADJUSTED[lead]) == pytest.approx(18.0, abs=1.0)


def test_parameters_come_from_the_description(dyn):
    desc = dyn.desc
    raw = {**desc.raw, "motion": {**desc.raw["motion"], "setpoint_filter_s": 0.0}}
    other = dataclasses.replace(desc, raw=raw)
    par = motion_parameters(other)
    assert par.setpoint_filter_s == 0.0 and np.array_equal(par.speed_deg_s, desc.speed_deg_s)
    assert np.array_equal(par.jerk_deg_s3, [10430, 6491, 13481, 37617, 9362, 9935])
    with pytest.raises(ValueError, match=r"\[motion\]"):
        motion_parameters(dataclasses.replace(desc, raw={k: v for k, v in desc.raw.items() if k != "motion"}))
    with pytest.raises(ValueError, match="jerk_deg_s3"):
        motion_parameters(dataclasses.replace(desc, raw={**desc.raw, "motion": {"acc_torque_share": 0.5}}))


def test_exact_machine_data_speeds():
    from krlopt.robot.description import load_robot

    assert np.array_equal(load_robot().speed_deg_s, [116.8, 111.5, 112.0, 179.0, 172.0, 220.0])


# --------------------------------------------------------------- calibration and validation


def _timed(dyn, model, run):
    """The duration as the thesis timed its measurements (6.2): a low summed-power threshold."""
    return power_timed_duration(dyn, run, dyn.desc.raw["motion"]["thesis_timing_power_share"])


def test_power_timing_by_hand():
    """A made-up power trace: |sum P| above 6 % of its peak strictly between t = 1 and t = 3."""
    t = np.linspace(0.0, 4.0, 401)
    speed = np.where((t > 1) & (t < 3), 1.0, 0.01)[:, None] * np.ones((1, 6))
    fake = SimpleNamespace(torques=lambda q, qd, qdd: np.ones_like(qd))
    run = SimpleNamespace(t=t, q=np.zeros((401, 6)), qd=np.degrees(speed), qdd=np.zeros((401, 6)))
    assert power_timed_duration(fake, run, 0.06) == pytest.approx(2.99 - 1.01)  # first/last sample above


def test_calibration_thesis_move_takes_its_measured_1_2_s(dyn, model):
    """The free constant (acc_torque_share) is the root of 'original move = 1.20 s as the thesis
    timed it' (between crossings of 6 % of the peak summed power; the share is fitted with the
    friction on the two energies: tools/study_controller_model.py)."""
    run = model.run(dyn, START, [PtpSegment(HOME)], step=0.001)
    assert _timed(dyn, model, run) == pytest.approx(1.20, abs=0.005)  # measured 1.20 +- 0.03 s
    assert run.duration_s == pytest.approx(1.528, abs=0.005)  # to standstill: the filter's tails

    def excess(k):
        m = ControllerMotion(dataclasses.replace(model.params, acc_torque_share=k))
        return _timed(dyn, m, m.run(dyn, START, [PtpSegment(HOME)], step=0.001)) - 1.2

    assert brentq(excess, 0.3, 1.0, xtol=1e-5) == pytest.approx(model.params.acc_torque_share, abs=0.002)
    # with the identified friction the same timing gives 1.17 s: inside the measurement's 0.03 s
    wet = build_dynamics()
    assert _timed(wet, model, model.run(wet, START, [PtpSegment(HOME)], step=0.001)) == \
        pytest.approx(1.20, abs=0.03)


def test_superposition_is_the_sum_of_two_synchronous_ptps(dyn, model):
    """The blend (default): the second rest-to-rest PTP starts at the switch time and adds."""
    assert model.params.blend == "superpose"
    raw = ControllerMotion(dataclasses.replace(model.params, setpoint_filter="none"))
    run = raw.run(dyn, START, VIA_PROGRAM)
    ts = run.info["switch_s"][0]
    first = raw.run(dyn, START, [PtpSegment(ADJUSTED)])
    second = raw.run(dyn, ADJUSTED, [PtpSegment(HOME)])
    t = run.t
    q1 = np.array([np.interp(t, first.t, first.q[:, i], right=ADJUSTED[i]) for i in range(6)]).T
    q2 = np.array([np.interp(t - ts, second.t, second.q[:, i], left=ADJUSTED[i]) for i in range(6)]).T
    assert np.allclose(run.q, q1 + q2 - ADJUSTED, atol=0.05)
    assert run.duration_s == pytest.approx(ts + second.duration_s)
    # after the first PTP has ended the motion is the second's straight line in joint space
    after = t > first.duration_s + 1e-9
    s = (run.q[after] - ADJUSTED) / (HOME - ADJUSTED)
    assert np.allclose(s, s[:, :1], atol=1e-9)


def test_validation_figures_of_the_model(dyn, model):
    """Not tuned on: the adjusted via program's time; the via krlopt writes today, the midpoint.

    The model's figures (README "The motion the controller runs"): as the thesis timed it the
    adjusted program runs +0.07 s longer (+0.04 s to standstill); the measured +0.2 s is NOT
    reproduced (the xfail below holds the miss). Energies: the rigid executed motion; with the
    identified friction they are a CALIBRATION (test_energy_drawn.py), not a validation.
    """
    base = simulate(dyn, START, HOME, None, motion=model)
    adj = simulate(dyn, START, HOME, ADJUSTED, motion=model)
    assert adj.duration_s - base.duration_s == pytest.approx(0.040, abs=0.01)
    fine = [model.run(dyn, START, segs, step=0.001) for segs in ([PtpSegment(HOME)], VIA_PROGRAM)]
    assert _timed(dyn, model, fine[1]) - _timed(dyn, model, fine[0]) == pytest.approx(0.072, abs=0.01)
    assert adj.info["switch_s"][0] > 0.5 * adj.info["plan_s"][0]  # C_DIS 500 mm, after the half
    # two half-way PTPs take longer than one: a via at the midpoint costs a little time
    mid = simulate(dyn, START, HOME, (START + HOME) / 2, motion=model)
    assert mid.duration_s - base.duration_s == pytest.approx(0.047, abs=0.01)
    today = np.array([-14.5307, -90.1963, 98.82, -9.3408, 8.1869, 22.7538])  # optimize_via, 1.2 s
    assert simulate(dyn, START, HOME, today, motion=model).duration_s - base.duration_s == \
        pytest.approx(0.189, abs=0.01)
    # the executed motion's rigid dc-bus energies (measured gear-side incl. friction: 2553 / 2254 J)
    assert base.energies["dc-bus"] == pytest.approx(2142.8, rel=0.005)
    assert adj.energies["dc-bus"] == pytest.approx(1685.4, rel=0.005)


@pytest.mark.xfail(strict=True, reason="the model predicts +0.07 s (as the thesis timed it) for the thesis' "
                   "adjusted via program, measured +0.2 s (README: the wrist accelerations are the "
                   "assumption most likely to blame)")
def test_validation_adjusted_program_takes_the_measured_extra_time(dyn, model):
    fine = [model.run(dyn, START, segs, step=0.001) for segs in ([PtpSegment(HOME)], VIA_PROGRAM)]
    assert 0.12 <= _timed(dyn, model, fine[1]) - _timed(dyn, model, fine[0]) <= 0.28


# --------------------------------------------------------------- simulate CLI

AX = "{{A1 {},A2 {},A3 {},A4 {},A5 {},A6 {}}}"


def _cli(*args):
    res = CliRunner().invoke(cli, ["simulate", "--start", AX.format(*START), "--end", AX.format(*HOME),
                                   "--format", "json", *args])
    return res


def test_cli_controller_durations():
    import json

    plain = _cli("--motion", "controller", "--no-via")
    assert plain.exit_code == 0, plain.output
    doc = json.loads(plain.stdout)
    assert doc["motion"] == "controller" and doc["via_deg"] is None
    # to standstill; the thesis' power-threshold timing of the same motion is 1.20 s (calibration)
    assert doc["duration_s"] == pytest.approx(1.528, abs=0.01)
    via = json.loads(_cli("--via", AX.format(*ADJUSTED), "--cdis", "500").stdout)
    assert via["motion"] == "controller"
    assert via["duration_s"] - doc["duration_s"] == pytest.approx(0.040, abs=0.01)
    # the thesis' own timing (6.2: a low power threshold) of its measured 1.20 +- 0.03 s, on the
    # rigid-body power as in the calibration; 4 ms samples
    assert doc["power_timing_share"] == 0.06
    assert doc["duration_power_timed_s"] == pytest.approx(1.20, abs=0.03)
    tight = json.loads(_cli("--via", AX.format(*ADJUSTED), "--cdis", "5").stdout)
    assert tight["duration_s"] > via["duration_s"]
    slow = json.loads(_cli("--no-via", "--vel", "50").stdout)
    # the thesis move is acceleration-bound (A2 peaks at 69.5 of 111.5 deg/s): VEL 50 % cuts the
    # top of the profile only
    assert slow["duration_s"] > doc["duration_s"] + 0.1


def test_cli_polynomial_is_unchanged_and_implied():
    import json

    poly = json.loads(_cli("--motion", "polynomial", "--duration", "1.2", "--no-friction").stdout)
    implied = json.loads(_cli("--duration", "1.2", "--no-friction").stdout)
    assert poly == implied and poly["motion"] == "polynomial"
    assert poly["energies_j"]["dc-bus"] == pytest.approx(2426.5, rel=0.002)
    assert json.loads(_cli("--model", "thesis2023", "--duration", "1.2").stdout)["motion"] == "polynomial"


@pytest.mark.parametrize("args", [["--no-via", "--via", AX.format(*ADJUSTED)],
                                  ["--motion", "controller", "--duration", "1.2"],
                                  ["--motion", "controller", "--model", "thesis2023"]])
def test_cli_bad_combinations(args):
    res = _cli(*args)
    assert res.exit_code == 2 and "Error" in res.output


# --------------------------------------------------------------- structural variants as data


def _variant(desc, **keys):
    raw = {**desc.raw, "motion": {**desc.raw["motion"], **keys}}
    return ControllerMotion(motion_parameters(dataclasses.replace(desc, raw=raw)))


def test_the_first_model_is_one_line_of_data_away(dyn):
    """blend = "replan" and k = 0.6666 give back the first model's figures (README study table)."""
    first = _variant(dyn.desc, blend="replan", acc_torque_share=0.6666)
    base = simulate(dyn, START, HOME, None, motion=first)
    adj = simulate(dyn, START, HOME, ADJUSTED, motion=first)
    assert base.duration_s == pytest.approx(1.20, abs=0.005)
    assert adj.duration_s - base.duration_s == pytest.approx(0.080, abs=0.005)
    assert base.energies["dc-bus"] == pytest.approx(3059.6, rel=0.005)
    assert adj.energies["dc-bus"] == pytest.approx(2080.5, rel=0.005)


@pytest.mark.parametrize("kind", ["first_order", "second_order"])
def test_iir_filters_settle_at_their_tolerance(dyn, kind):
    m = _variant(dyn.desc, setpoint_filter=kind, standstill_tolerance_deg=0.01)
    run = m.run(dyn, START, [PtpSegment(HOME)])
    assert np.abs(run.q[-1] - HOME).max() == pytest.approx(0.01, abs=1e-4)  # standstill: the tolerance
    assert run.duration_s > run.info["planned_end_s"] + m.params.setpoint_filter_s / 2
    assert np.allclose(run.q[0], START) and np.abs(run.qd[0]).max() < 1e-9
    # a linear filter keeps the derivatives consistent
    assert np.allclose(np.gradient(run.q, run.t, axis=0)[2:-2], run.qd[2:-2], atol=0.5)


def test_bad_structure_keys_name_the_section(dyn):
    for key, value in (("blend", "overlap"), ("setpoint_filter", "fir"), ("acceleration", "guess")):
        with pytest.raises(ValueError, match=rf"\[motion\] {key}"):
            _variant(dyn.desc, **{key: value})


@pytest.mark.parametrize("blend", ["superpose", "replan"])
def test_after_an_exact_stop_the_next_segment_commands(dyn, model, blend):
    """``segment`` and the speed limit in force: after an exact stop the next PTP commands from
    the end of the previous plan on (they used to stay with the first segment: a faster first
    PTP's limit was applied to a slower second one)."""
    m = ControllerMotion(dataclasses.replace(model.params, blend=blend))
    run = m.run(dyn, START, [PtpSegment(ADJUSTED, vel_percent=100.0), PtpSegment(HOME, vel_percent=40.0)])
    first_end = run.info["plan_s"][0]
    later = run.t >= first_end
    assert np.all(run.segment[later] == 1) and np.all(run.segment[~later] == 0)
    speeds = dyn.desc.speed_deg_s
    assert np.allclose(run.speed_limit_deg_s[later], 0.4 * speeds)
    assert np.allclose(run.speed_limit_deg_s[~later], speeds)
    # a via equal to the start takes no time: the move's own VEL is in force from the start
    run = m.run(dyn, START, [PtpSegment(START, 30.0, approx=Approximation("cdis", 500.0)), PtpSegment(HOME)])
    assert np.all(run.segment == 1) and np.allclose(run.speed_limit_deg_s, speeds)


def test_a_blend_ruckig_cannot_synchronise_is_a_planning_error():
    """The replan variant's blend on samples/traces/calibration line 38 (a finite-difference
    step of the robust search): ruckig's binding RAISES RuckigError there (step 2, t sync) rather
    than returning an error result; it was reported as an internal error and failed the move."""
    from krlopt.motion.base import PlanningError
    from krlopt.motion.controller import _Planner

    jerk = [1549.637581429489, 1605.632888993747, 727.9389983353653, 8455.942550430576, 7077.54643283132,
            9935]
    state = (np.array([-47.84999999999999, -76.50500000000001, 101.615, -37.40249999999999,
                       -31.52499999999999, 17.55349999999998]),
             np.array([32.80357280357281, -33.98891198891199, 15.40940940940942, 179, 149.8213598213598,
                       -210.3094941094942]), np.zeros(6))
    replan = ([32.8035728035728, 33.98891198891198, 15.40940940940942, 179, 149.8213598213598,
               218.8935550935551],
              [129.327699983468, 134.00088578119, 60.75141537038544, 1151.220039242654, 863.4750284528864,
               34569.82912847649], jerk)
    target = np.array([-30.0, -95, 110, 60, 50, -100])
    with pytest.raises(PlanningError, match="segment 3"):
        _Planner(jerk).plan(state, target, np.array(replan[0]), np.ones((6, 2)), 2, replan)
