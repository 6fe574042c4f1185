"""worst_margins' compiled pass against the limits' own numpy margins: the same floats, bit for bit.

The reference is ``np.min`` of each limit's ``margin`` (the numpy arithmetic the limits define),
on controller runs of the thesis move (the search's grid and the fine one, every variant of the
description's set) and on hand-made motions with NaN, infinities and limits the pass does not
take (lists, another axis count).
"""

from __future__ import annotations

import numpy as np
import pytest

from krlopt.motion.base import SampledMotion
from krlopt.motion.controller import ControllerMotion
from krlopt.motion.variants import motion_variants
from krlopt.optimize.evaluate import run_and_evaluate
from krlopt.optimize.executed import MoveSpec
from krlopt.optimize.limits import (
    AccelerationLimit,
    AxisRangeLimit,
    MotionEvaluation,
    SpeedLimit,
    TimeBudget,
    TorqueLimit,
    standard_limits,
    worst_margins,
)
from krlopt.robot.description import load_robot
from krlopt.robot.dynamics import build_dynamics
from tests.thesis import END, START


def _numpy(ev, limits):
    return np.array([float(np.min(limit.margin(ev))) for limit in limits])


def _same(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape and a.tobytes() == b.tobytes(), (a, b)


@pytest.mark.parametrize("step", [0.004, 0.008])
def test_controller_runs_of_every_variant_give_the_numpy_margins(step):
    desc = load_robot(None)
    model = ControllerMotion()
    for v in motion_variants(desc, None):
        dyn = build_dynamics(v.desc)
        for via in (None, (START + END) / 2 + 7.0):
            spec = MoveSpec()
            segments = spec.original(END) if via is None else spec.rewritten(via, END)
            ev = run_and_evaluate(dyn, model, START, segments, step=step)
            limits = standard_limits(v.desc) + [TimeBudget(1.5)]
            _same(worst_margins(ev, limits), _numpy(ev, limits))


def _motion(n=40, seed=3):
    rng = np.random.default_rng(seed)
    q, qd, qdd = (rng.normal(0, s, (n, 6)) for s in (90.0, 150.0, 400.0))
    t = np.linspace(0, 1, n)
    limit = np.broadcast_to(rng.uniform(50, 200, 6), (n, 6))
    return SampledMotion("test", t, q, qd, qdd, 1.0, t[1], 1.0 / n, np.zeros(n, int), limit), rng


def _limits():
    return [AxisRangeLimit(np.full(6, -170.0), np.full(6, 150.0)), SpeedLimit(),
            AccelerationLimit(np.linspace(200, 700, 6)), TorqueLimit(np.linspace(100, 2000, 6))]


def test_random_motions_nan_and_inf_give_the_numpy_margins():
    m, rng = _motion()
    tau = rng.normal(0, 900, m.q.shape)
    ev = MotionEvaluation(m, tau, tau * 0)
    limits = _limits()
    _same(worst_margins(ev, limits), _numpy(ev, limits))
    for arr in (m.q, m.qd, m.qdd, tau):
        for bad in (np.nan, np.inf, -np.inf):
            old = arr[7, 2]
            arr[7, 2] = bad
            _same(worst_margins(ev, limits), _numpy(ev, limits))
            arr[7, 2] = old
    zero = m.speed_limit_deg_s.copy()
    zero[3, 1] = 0.0  # the 1e-12 floor
    ev0 = MotionEvaluation(SampledMotion(**{**vars(m), "speed_limit_deg_s": zero}), tau, tau * 0)
    _same(worst_margins(ev0, limits), _numpy(ev0, limits))


def test_order_duplicates_and_limits_the_pass_does_not_take():
    m, rng = _motion(seed=5)
    tau = rng.normal(0, 900, m.q.shape)
    ev = MotionEvaluation(m, tau, tau * 0)
    a, s, c, t = _limits()
    listed = TorqueLimit([500.0] * 6)  # a list, not an array: numpy's margin
    limits = [t, TimeBudget(0.9), s, TorqueLimit(np.full(6, 300.0)), listed, c, a, s]
    _same(worst_margins(ev, limits), _numpy(ev, limits))
    listed_tau = MotionEvaluation(m, tau.tolist(), tau * 0)  # not an array: every limit through numpy
    _same(worst_margins(listed_tau, limits), _numpy(listed_tau, limits))
