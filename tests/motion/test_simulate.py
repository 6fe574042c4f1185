"""simulate(): vectorised power and energies, peaks, margins, the work-energy identity."""

import numpy as np
import pinocchio as pin
import pytest

from krlopt.motion.energy import per_axis_breakdown
from krlopt.motion.simulate import simulate

from .standin import PinStandIn

START = np.array([-53.8, -70.34, 98.82, -69.87, -58.7, 55.7])
END = np.array([-7.61, -119.27, 88.49, 10.27, 32.41, -10.19])


@pytest.fixture(scope="module")
def dyn():
    return PinStandIn()


def test_record_is_consistent(dyn):
    sim = simulate(dyn, START, END, duration=1.2, step=0.01)
    assert sim.samples == 121 and sim.duration_s == 1.2
    tau = dyn.torques(np.deg2rad(sim.q), np.deg2rad(sim.qd), np.deg2rad(sim.qdd))
    assert np.allclose(sim.tau, tau)
    assert np.allclose(sim.power, tau * np.deg2rad(sim.qd))
    e = sim.energies
    assert e["regen"] <= e["dc-bus"] + 1e-12 <= e["per-axis"] + 2e-12
    assert sim.energy_j == e["dc-bus"]
    assert np.allclose(sim.energy_per_axis_j, per_axis_breakdown(sim.power, sim.energy_dt_s))
    assert sim.energy_dt_s == pytest.approx(1.2 / 121)
    assert sim.energy_per_axis_j.sum() == pytest.approx(e["per-axis"])
    assert np.allclose(sim.peak_speed_deg_s, 1.875 * np.abs(END - START) / 1.2, rtol=1e-3)
    assert sim.speed_margin_min_deg_s == pytest.approx(
        (sim.speed_limit_deg_s - sim.peak_speed_deg_s).min()
    )
    summary = sim.summary()
    assert len(summary["energy_per_axis_j"]) == 6 and summary["samples"] == 121


def test_energy_model_choice_and_vel_percent(dyn):
    sim = simulate(dyn, START, END, duration=1.2, step=0.01, energy_model="per-axis", vel_percent=50)
    assert sim.energy_j == sim.energies["per-axis"]
    assert np.allclose(sim.speed_limit_deg_s, dyn.desc.speed_deg_s / 2)


def test_default_duration_is_the_estimate(dyn):
    from krlopt.motion.duration import estimate_duration

    sim = simulate(dyn, START, END, step=0.01)
    assert sim.duration_s == pytest.approx(estimate_duration(dyn.desc, START, END))


def test_work_energy_identity(dyn):
    """Rest to rest, no compensation: the net work (regen) equals the potential energy change."""
    sim = simulate(dyn, START, END, via_deg=START + 0.3 * (END - START), duration=1.2, step=0.0005)
    m, d = dyn.model, dyn.data
    dv = pin.computePotentialEnergy(m, d, np.deg2rad(END)) - pin.computePotentialEnergy(
        m, d, np.deg2rad(START)
    )
    # the energy sums use dt = t_e / N (the thesis' convention); the integral is N / (N - 1) of it
    work = sim.energies["regen"] * sim.samples / (sim.samples - 1)
    assert abs(dv) > 10 and work == pytest.approx(dv, rel=1e-5)
    assert np.trapezoid(sim.power.sum(axis=1), sim.t) == pytest.approx(dv, rel=1e-5)
