"""Joint friction in the dynamics: the law, its derivatives, the model switch and the cache."""

import re

import numpy as np
import pytest

from krlopt.optimize.problem import ViaProblem
from krlopt.robot.dynamics import build_dynamics
from krlopt.robot.friction import Friction, load_friction
from tests.thesis import END, START


@pytest.fixture(scope="module")
def dyns():
    return build_dynamics(), build_dynamics(friction=False)


def _state(seed=0, n=7):
    rng = np.random.default_rng(seed)
    return rng.uniform(-1, 1, (n, 6)), rng.uniform(-2, 2, (n, 6)), rng.uniform(-5, 5, (n, 6))


def test_friction_is_the_difference_and_follows_its_law(dyns):
    fric, rigid = dyns
    q, qd, qdd = _state()
    f = fric.friction
    diff = fric.torques(q, qd, qdd) - rigid.torques(q, qd, qdd)
    # by hand: Coulomb * tanh(qd / v_s) + viscous * qd (no static term in the description)
    expected = f.coulomb_nm * np.tanh(qd / f.sign_speed_rad_s) + f.viscous_nms * qd
    assert np.allclose(diff, expected, atol=1e-9)
    assert np.all(diff * qd >= 0)  # friction never feeds the axis
    assert np.allclose(fric.gravity(q), rigid.gravity(q))  # a holding arm has no friction torque
    assert np.allclose(fric.friction_torques(qd), expected)


def test_derivatives_with_friction_agree_three_ways_and_with_finite_differences(dyns):
    fric, _ = dyns
    q, qd, qdd = _state(1)
    fast, ref, cs = fric.derivatives(q, qd, qdd), fric.derivatives_reference(q, qd, qdd), \
        fric.derivatives_complex_step(q, qd, qdd)
    for a, b, c in zip(fast, ref, cs, strict=True):
        assert np.allclose(a, b, atol=1e-7) and np.allclose(a, c, atol=1e-7)
    h = 1e-6
    for j in range(6):
        e = np.zeros(6)
        e[j] = h
        fd = (fric.torques(q, qd + e, qdd) - fric.torques(q, qd - e, qdd)) / (2 * h)
        assert np.allclose(fast[1][:, :, j], fd, rtol=1e-5, atol=1e-3)


def test_jvp_includes_friction(dyns):
    fric, _ = dyns
    q, qd, qdd = _state(2)
    rng = np.random.default_rng(3)
    dirs = rng.normal(size=(3, 4, len(q), 6))
    dq, dqd, dqdd = fric.derivatives(q, qd, qdd)
    expected = sum(np.einsum("nij,knj->kni", d, v) for d, v in zip((dq, dqd, dqdd), dirs, strict=True))
    assert np.allclose(fric.jvp(q, qd, qdd, *dirs), expected, atol=1e-8)
    tau, _ = fric.torques_jvp(q, qd, qdd, *dirs)
    assert np.allclose(tau, fric.torques(q, qd, qdd))


def test_optimiser_gradient_stays_exact_with_friction(dyns):
    fric, _ = dyns
    p = ViaProblem(fric, START, END, 1.2)
    via = (START + END) / 2 + 3.1
    g = p.gradient(via)
    h = 1e-5
    fd = np.array([(p.objective(via + h * e) - p.objective(via - h * e)) / (2 * h) for e in np.eye(6)])
    assert np.allclose(g, fd, rtol=1e-5, atol=1e-5 * np.abs(fd).max())


def test_model_switch_and_cache_key(dyns):
    fric, rigid = dyns
    assert fric.friction is not None and rigid.friction is None and fric is not rigid
    assert build_dynamics() is fric  # cached
    assert build_dynamics(model="thesis2023").friction is None  # never for the thesis' model


def test_stribeck_term_and_its_slope():
    f = Friction(np.full(6, 10.0), np.full(6, 2.0), np.full(6, 5.0), np.full(6, 0.1), 0.01)
    qd = np.linspace(-1, 1, 41)[:, None] * np.ones(6)
    tau = f.torque(qd)
    assert tau[20] == pytest.approx(np.zeros(6))  # at rest
    # just above the smoothing speed: Coulomb + static excess
    assert f.torque(np.full((1, 6), 0.05))[0, 0] == pytest.approx((10 + 5 * np.exp(-0.25)) * np.tanh(5) + 0.1)
    h = 1e-7
    fd = (f.torque(qd + h) - f.torque(qd - h)) / (2 * h)
    assert np.allclose(f.slope(qd), fd, rtol=1e-5, atol=1e-4)


def test_description_without_friction_section(dyns):
    desc = dyns[0].desc
    assert load_friction(desc) is not None

    class Bare:
        raw: dict = {}
        path = "bare.toml"

    assert load_friction(Bare()) is None


@pytest.mark.parametrize("extra, message", [
    ({"coulomb_nm": ["a"] * 6}, "coulomb_nm must be six finite values >= 0"),
    ({"viscous_nms": [1.0] * 5}, "viscous_nms must be six finite values >= 0"),
    ({"sign_speed_rad_s": "fast"}, "sign_speed_rad_s must be a finite number > 0, got 'fast'"),
    ({"sign_speed_rad_s": 0.0}, "sign_speed_rad_s must be a finite number > 0, got 0.0"),
    ({"sign_speed_rad_s": float("inf")}, "sign_speed_rad_s must be a finite number > 0, got inf"),
])
def test_bad_friction_section_is_a_robot_error_naming_the_file(extra, message):
    """Text where numbers belong was a bare ValueError (a traceback), not an error naming the file."""
    from krlopt.errors import RobotError

    class Desc:
        path = "my-robot.toml"
        raw = {"friction": {"coulomb_nm": [1.0] * 6, "viscous_nms": [1.0] * 6, **extra}}

    with pytest.raises(RobotError, match=r"my-robot\.toml: \[friction\] " + re.escape(message)):
        load_friction(Desc())


# #24 seam: friction is a term after the RNEA with its parameters passed in (interface I2)
def test_with_friction_is_the_rigid_torque_plus_the_friction_and_builds_no_model():
    import dataclasses

    from krlopt.robot.dynamics import build_dynamics
    from krlopt.robot.friction import Friction

    rigid = build_dynamics(friction=False)
    fr = Friction(np.full(6, 30.0), np.full(6, 5.0), np.zeros(6), np.full(6, 0.05))
    wet = rigid.with_friction(fr)
    assert wet.model is rigid.model and wet.fast is rigid.fast and wet.friction is fr
    rng = np.random.default_rng(7)
    q, qd, qdd = (rng.uniform(-1, 1, (20, 6)) for _ in range(3))
    assert np.allclose(wet.torques(q, qd, qdd), rigid.torques(q, qd, qdd) + fr.torque(qd), atol=1e-9)
    assert wet.with_friction(None).friction is None and rigid.friction is None  # rigid unchanged
    # build_dynamics: another [friction] on the same description object reuses the built models
    desc = rigid.desc
    other = dataclasses.replace(desc, raw={**desc.raw, "friction": {
        **desc.raw["friction"], "coulomb_nm": [2 * x for x in desc.raw["friction"]["coulomb_nm"]]}})
    a, b = build_dynamics(other, friction=False), build_dynamics(other)
    assert b.model is a.model and b.friction is not None
    assert np.allclose(b.friction.coulomb_nm, 2 * build_dynamics(desc).friction.coulomb_nm)


def test_without_stribeck_term_the_torque_is_the_full_law_bit_for_bit():
    """No static excess (the description's default): the shortcut that skips F_s exp(..) gives
    the full law's torques exactly, at rest, slow (the tanh ramp) and fast, both signs."""
    rng = np.random.default_rng(3)
    f = Friction(rng.random(6) * 50, rng.random(6) * 20, np.zeros(6), np.full(6, 0.05))
    qd = np.concatenate([np.zeros((1, 6)), rng.normal(size=(200, 6)) * 0.02, rng.normal(size=(200, 6)) * 3])
    stribeck = f.static_nm * np.exp(-(qd / f.stribeck_rad_s) ** 2)
    full = (f.coulomb_nm + stribeck) * np.tanh(qd / f.sign_speed_rad_s) + f.viscous_nms * qd
    assert np.array_equal(f.torque(qd), full)


def test_in_place_torque_is_the_law_bit_for_bit():
    """torque() computes F_c tanh(qd / v_s) + F_v qd in place (no static excess) and with the
    exp otherwise: the same floats as the law written out, for arrays, rows and a scaled copy."""
    rng = np.random.default_rng(11)
    qd = rng.normal(0, 0.8, (216, 6))
    qd[::7] = 0.0
    f = Friction(rng.uniform(5, 60, 6), rng.uniform(1, 30, 6), np.zeros(6), np.full(6, 0.05))
    for x in (qd, qd[5], qd[:, :], qd.T.copy().T):
        law = f.coulomb_nm * np.tanh(x / f.sign_speed_rad_s) + f.viscous_nms * x
        assert f.torque(x).tobytes() == np.ascontiguousarray(law).tobytes()
    assert f.torque(qd).tobytes() == f.torque(qd).tobytes() and qd[3].tobytes() == qd[3].copy().tobytes()
    static = Friction(f.coulomb_nm, f.viscous_nms, rng.uniform(1, 9, 6), f.stribeck_rad_s)
    law = (static.coulomb_nm + static.static_nm * np.exp(-(qd / static.stribeck_rad_s) ** 2)) \
        * np.tanh(qd / static.sign_speed_rad_s) + static.viscous_nms * qd
    assert static.torque(qd).tobytes() == law.tobytes()
    s = f.scaled(1.2, 0.8)
    law = s.coulomb_nm * np.tanh(qd / s.sign_speed_rad_s) + s.viscous_nms * qd
    assert s.torque(qd).tobytes() == law.tobytes()


def test_a_shared_sign_gives_the_same_torques_and_stays_unchanged():
    """Frictions on one motion share tanh(qd / v_s) (run_and_evaluate_shared): torque(qd, sign)
    is torque(qd) bit for bit, with and without a static excess, and leaves ``sign`` as it was."""
    rng = np.random.default_rng(12)
    qd = rng.normal(0, 0.8, (100, 6))
    base = Friction(rng.uniform(5, 60, 6), rng.uniform(1, 30, 6), np.zeros(6), np.full(6, 0.05))
    sign = base.sign_of(qd)
    kept = sign.copy()
    for f in (base, base.scaled(1.25, 1.25), base.scaled(0.75, 0.75),
              Friction(base.coulomb_nm, base.viscous_nms, np.full(6, 3.0), base.stribeck_rad_s)):
        assert f.torque(qd, sign).tobytes() == f.torque(qd).tobytes()
        assert sign.tobytes() == kept.tobytes()
