"""The compiled superposed run (krlopt/motion/setpoint_kernels.py) against the numpy path it
replaces: the same sampled motion, bit for bit, on several moves, every stored variant, every
setpoint filter and approximation mode, slowed PDATs, a tool, a segment that does not move and a
blended end."""

import dataclasses

import numpy as np
import pytest

import krlopt.motion.controller as controller
from krlopt.krl.model import Frame
from krlopt.motion.base import Approximation, NextMotion, PtpSegment
from krlopt.motion.controller import ControllerMotion
from krlopt.motion.setpoint_kernels import segments_at
from krlopt.motion.variants import stored_variants
from krlopt.robot.description import load_robot
from krlopt.robot.dynamics import build_dynamics
from tests.thesis import ADJUSTED, END, START

FIELDS = ("t", "q", "qd", "qdd", "segment", "speed_limit_deg_s")


def _both(dyn, start, segments, tool=None, step=0.004, model=None, monkeypatch=None):
    model = model or ControllerMotion()
    monkeypatch.setattr(controller, "_COMPILED", True)
    fast = model.run(dyn, start, segments, tool=tool, step=step)
    monkeypatch.setattr(controller, "_COMPILED", False)
    slow = model.run(dyn, start, segments, tool=tool, step=step)
    monkeypatch.setattr(controller, "_COMPILED", True)
    return fast, slow


def _assert_same(fast, slow):
    for name in FIELDS:
        a, b = getattr(fast, name), getattr(slow, name)
        assert a.shape == b.shape and np.array_equal(a, b), name
    assert fast.duration_s == slow.duration_s
    assert fast.info.keys() == slow.info.keys()
    for key, value in slow.info.items():
        if isinstance(value, np.ndarray):
            assert np.array_equal(fast.info[key], value), key
        else:
            assert fast.info[key] == value, key


def _moves():
    rng = np.random.default_rng(7)
    lo, hi = np.minimum(START, END) - 20.0, np.maximum(START, END) + 20.0
    vias = [ADJUSTED] + [lo + rng.random(6) * (hi - lo) for _ in range(4)]
    nxt = NextMotion("line 9: PTP P9", PtpSegment(np.array([0.0, -100.0, 100.0, 0.0, 30.0, 0.0])))
    out = [[PtpSegment(END)]]
    for k, via in enumerate(vias):
        approx = (Approximation("cdis", 500.0), Approximation("cptp", 50.0),
                  Approximation("cvel", 80.0))[k % 3]
        vel, acc = (100.0, 100.0) if k % 2 == 0 else (55.0, 40.0)
        out.append([PtpSegment(via, vel, acc, approx), PtpSegment(END)])
    out.append([PtpSegment(ADJUSTED, approx=Approximation("cdis", 100.0)),
                PtpSegment(START, 70.0, 60.0, Approximation("cptp", 30.0)), PtpSegment(END)])
    out.append([PtpSegment(START.copy(), approx=Approximation("cdis", 500.0)), PtpSegment(END)])  # no motion
    out.append([PtpSegment(ADJUSTED, approx=Approximation("cdis", 500.0)),
                PtpSegment(END, approx=Approximation("cdis", 200.0), blend_into=nxt)])
    return out


@pytest.fixture(scope="module")
def variants():
    return [(v.name, build_dynamics(v.desc)) for v in stored_variants(load_robot())]


@pytest.mark.parametrize("step", [0.004, 0.008])
def test_every_variant_and_move_bit_for_bit(variants, step, monkeypatch):
    compiled = 0
    real = ControllerMotion._superposed_compiled

    def counted(self, *args):
        nonlocal compiled
        compiled += 1
        return real(self, *args)

    monkeypatch.setattr(ControllerMotion, "_superposed_compiled", counted)
    for _, dyn in variants:
        for segments in _moves():
            _assert_same(*_both(dyn, START, segments, step=step, monkeypatch=monkeypatch))
    assert compiled > 0.6 * len(variants) * len(_moves())  # most variants take the compiled path


def test_with_a_tool(variants, monkeypatch):
    dyn = variants[0][1]
    frame = Frame(100.0, -50.0, 300.0, 10.0, 20.0, 30.0)
    for tool in (np.array([100.0, -50.0, 300.0, 10.0, 20.0, 30.0]), frame):
        for segments in _moves()[1:]:
            _assert_same(*_both(dyn, START, segments, tool=tool, monkeypatch=monkeypatch))
    frame.z = 600.0  # the same frame object, changed: its new TCP, not the kept one
    _assert_same(*_both(dyn, START, _moves()[1], tool=frame, monkeypatch=monkeypatch))


@pytest.mark.parametrize("changes", [{"setpoint_filter": "none"}, {"setpoint_filter_s": 0.0},
                                     {"setpoint_filter": "moving_average_lag", "setpoint_filter_lag_s": 0.0},
                                     {"setpoint_filter": "second_order"},
                                     {"setpoint_filter": "moving_average_lag", "setpoint_filter_lag_s": 0.05},
                                     {"blend_not_before": 0.2}, {"acceleration": "torque_rotor"},
                                     {"acceleration": "torque_directional",
                                      "acceleration_cap_deg_s2": [300.0, 200.0, 250.0, 260.0, 260.0, 400.0]}])
def test_other_filters_blend_starts_and_accelerations(variants, changes, monkeypatch):
    desc = load_robot()
    desc = dataclasses.replace(desc, raw={**desc.raw, "motion": {**desc.raw["motion"], **changes}})
    dyn = build_dynamics(desc)
    for segments in _moves():
        _assert_same(*_both(dyn, START, segments, monkeypatch=monkeypatch))


def test_speed_limited_blend_keeps_the_numpy_path(monkeypatch):
    desc = load_robot()
    desc = dataclasses.replace(desc, raw={**desc.raw, "motion": {**desc.raw["motion"],
                                                                 "blend_within_speed_limits": True}})
    dyn = build_dynamics(desc)
    called = []
    monkeypatch.setattr(ControllerMotion, "_superposed_compiled", lambda *a: called.append(a))
    ControllerMotion().run(dyn, START, _moves()[1])
    assert not called


def test_a_reused_planner_plans_as_a_fresh_one(variants, monkeypatch):
    """One ruckig planner per $AXIS_JERK serves every run: a run after others (replans from a
    moving state included) is the run a fresh planner gives."""
    for _, dyn in variants:
        monkeypatch.setattr(controller, "_PLANNERS", {})
        first = [ControllerMotion().run(dyn, START, segments) for segments in _moves()]
        again = [ControllerMotion().run(dyn, START, segments) for segments in reversed(_moves())]
        for a, b in zip(first, reversed(again), strict=True):
            _assert_same(a, b)


def test_percent_factors_at_full_vel_and_acc_are_the_law_exactly():
    """VEL/ACC 100 % (the shortcut: ones) gives what the law gives, (ACC/100)^p x min(1,
    (VEL/knee))^e, for every stored variant's parameters, and the law holds below 100 %."""
    for v in stored_variants(load_robot()):
        par = controller.motion_parameters(v.desc)
        for acc, vel in ((100.0, 100.0), (55.0, 100.0), (100.0, 40.0), (30.0, 70.0)):
            want = np.full(6, acc / 100.0)
            if par.acc_percent_exponent is not None:
                want = want ** par.acc_percent_exponent
            if par.vel_knee_percent is not None:
                knee = par.vel_knee_percent
                ratio = np.where(knee > 0, vel / np.maximum(knee, 1e-300), 1.0)
                want = want * np.minimum(1.0, ratio) ** par.vel_exponent
            got = controller.percent_factors(par, [acc, acc], [vel, vel])
            assert got.shape == (2, 6) and np.array_equal(got, np.vstack((want, want))), (v.name, acc, vel)


def test_segments_at_is_numpy_searchsorted_and_the_vel_scaled_speeds():
    """The compiled segment index and speed limits per sample against numpy's searchsorted over
    the segments' begins (zero-length segments and samples at a begin included)."""
    rng = np.random.default_rng(9)
    for _ in range(500):
        n = int(rng.integers(1, 5))
        lengths = rng.random(n) * (rng.random(n) > 0.2)
        begins = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
        t = np.sort(np.concatenate([rng.random(50) * (begins[-1] + 1.0), begins]))
        vel, speed = rng.choice([100.0, 55.0, 30.0, 12.5], n), rng.random(6) * 200
        bounds = np.append(begins[1:], np.inf)
        want = np.minimum(np.searchsorted(bounds, t, side="right"), n - 1)
        seg, limit = np.empty(len(t), dtype=np.int64), np.empty((len(t), 6))
        segments_at(t, begins, vel, speed, seg, limit)
        assert np.array_equal(seg, want)
        assert np.array_equal(limit, speed[None, :] * (vel / 100.0)[want][:, None])
