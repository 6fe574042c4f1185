"""The compiled RNEA against Pinocchio sample by sample (a second implementation), and its tangents."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from krlopt.krl.model import Frame, Load
from krlopt.robot.description import load_robot
from krlopt.robot.dynamics import build_dynamics
from krlopt.robot.fast_rnea import FastRnea

CASES = [
    {"compensation": False},
    {"compensation": True},
    {"compensation": True, "payload": Load(120.0, Frame(50, -30, 250, 10, 20, 30), (3.0, 2.0, 1.5))},
    {"compensation": False, "inertia": "urdf"},
]


def model_states(n=30, seed=7):
    """Model angles theta (N, 6) over the axis ranges and random speeds, accelerations."""
    desc = load_robot()
    rng = np.random.default_rng(seed)
    q = np.radians(rng.uniform(desc.axis_min_deg, desc.axis_max_deg, (n, 6)))
    th = np.radians(desc.offset_deg) + desc.sign * q
    return th, rng.uniform(-2.0, 2.0, (n, 6)), rng.uniform(-6.0, 6.0, (n, 6))


def fast_of(dyn):
    axis = None if dyn.comp_model is None else dyn.desc.compensation_axis - 1
    return FastRnea.from_model(dyn.model, dyn.comp_model, axis)


def pin_torques(dyn, th, thd, thdd):
    data = dyn.model.createData()
    out = np.array([pin.rnea(dyn.model, data, a, b, c) for a, b, c in zip(th, thd, thdd, strict=True)])
    if dyn.comp_model is not None:
        cdata, axis = dyn.comp_model.createData(), dyn.desc.compensation_axis - 1
        out[:, axis] -= [pin.computeGeneralizedGravity(dyn.comp_model, cdata, a)[axis] for a in th]
    return out


@pytest.mark.parametrize("kwargs", CASES)
def test_torques_equal_pin_rnea_sample_by_sample(kwargs):
    dyn = build_dynamics(**kwargs, friction=False)
    th, thd, thdd = model_states()
    np.testing.assert_allclose(fast_of(dyn).torques(th, thd, thdd), pin_torques(dyn, th, thd, thdd),
                               rtol=0, atol=1e-9)


@pytest.mark.parametrize("kwargs", CASES)
def test_derivatives_equal_pin_rnea_derivatives(kwargs):
    dyn = build_dynamics(**kwargs, friction=False)
    th, thd, thdd = model_states(12, seed=8)
    dq, dv, da = fast_of(dyn).derivatives(th, thd, thdd)
    data = dyn.model.createData()
    cdata = None if dyn.comp_model is None else dyn.comp_model.createData()
    for k in range(len(th)):
        pin.computeRNEADerivatives(dyn.model, data, th[k], thd[k], thdd[k])
        ref_q = data.dtau_dq.copy()
        if cdata is not None:
            axis = dyn.desc.compensation_axis - 1
            ref_q[axis] -= pin.computeGeneralizedGravityDerivatives(dyn.comp_model, cdata, th[k])[axis]
        mass = np.triu(data.M) + np.triu(data.M, 1).T
        np.testing.assert_allclose(dq[k], ref_q, rtol=0, atol=1e-9)
        np.testing.assert_allclose(dv[k], data.dtau_dv, rtol=0, atol=1e-9)
        np.testing.assert_allclose(da[k], mass, rtol=0, atol=1e-9)


def test_tangents_are_the_contraction_of_derivatives_and_skip_leading_joints():
    dyn = build_dynamics(payload=Load(80.0, Frame(0, 0, 200, 0, 0, 0), (1.0, 1.0, 1.0)))
    fast = fast_of(dyn)
    th, thd, thdd = model_states(20, seed=9)
    rng = np.random.default_rng(1)
    dirs = rng.normal(size=(3, 5, 20, 6))
    dirs[:, 1, :, :3] = 0.0  # a direction starting at joint 4: the kernel skips links 1-3 outwards
    dirs[:, 2, :, :5] = 0.0
    tau, dtau = fast.tangents(th, thd, thdd, *dirs)
    dq, dv, da = fast.derivatives(th, thd, thdd)
    expect = sum(np.einsum("kij,dkj->dki", m, x) for m, x in zip((dq, dv, da), dirs, strict=True))
    np.testing.assert_allclose(dtau, expect, rtol=0, atol=1e-8)
    np.testing.assert_allclose(tau, fast.torques(th, thd, thdd), rtol=0, atol=0)


def test_tangent_matches_central_differences():
    dyn = build_dynamics(friction=False)
    fast = fast_of(dyn)
    th, thd, thdd = model_states(10, seed=10)
    rng = np.random.default_rng(2)
    d = rng.normal(size=(3, 10, 6))
    _, dtau = fast.tangents(th, thd, thdd, d[0][None], d[1][None], d[2][None])
    h = 1e-6
    plus = fast.torques(th + h * d[0], thd + h * d[1], thdd + h * d[2])
    minus = fast.torques(th - h * d[0], thd - h * d[1], thdd - h * d[2])
    fd = (plus - minus) / (2 * h)
    np.testing.assert_allclose(dtau[0], fd, atol=1e-5 * np.abs(fd).max())


def test_dynamics_uses_the_compiled_kernel_and_keeps_the_numpy_one():
    dyn = build_dynamics(friction=False)
    assert dyn.fast is not None
    th, thd, thdd = model_states(15, seed=11)
    q = (th - np.radians(dyn.desc.offset_deg)) * dyn.desc.sign
    qd, qdd = thd * dyn.desc.sign, thdd * dyn.desc.sign
    numpy_tau = dyn.kernel(q.T, qd.T, qdd.T).T
    np.testing.assert_allclose(dyn.torques(q, qd, qdd), numpy_tau, rtol=0, atol=1e-9)
    assert build_dynamics(model="thesis2023").fast is None


@pytest.mark.parametrize("kwargs", CASES)
def test_axes_torques_are_the_model_kernel_in_controller_axes_bit_for_bit(kwargs):
    """Dynamics.torques' one compiled call (controller axes in and out) gives what the model
    kernel gives on theta = offset + sign q, times the sign, to the last bit (friction apart)."""
    dyn = build_dynamics(**kwargs)
    rng = np.random.default_rng(11)
    q, qd, qdd = rng.uniform(-2, 2, (40, 6)), rng.uniform(-2, 2, (40, 6)), rng.uniform(-9, 9, (40, 6))
    model = dyn.fast.torques(*dyn._to_model(q, qd, qdd)) * dyn.desc.sign
    friction = 0.0 if dyn.friction is None else dyn.friction.torque(qd)
    assert np.array_equal(dyn.torques(q, qd, qdd), model + friction)
