"""The synthetic sample traces in samples/traces/ measure as the model that made them says."""

import numpy as np
import pytest

from krlopt.measure.measure import measure
from krlopt.measure.read import read_trace
from krlopt.motion.simulate import simulate
from krlopt.robot.dynamics import build_dynamics
from tests.conftest import SAMPLES
from tests.thesis import ADJUSTED, START
from tests.thesis import END as HOME

TRACES = SAMPLES / "traces"


def test_readme_says_synthetic():
    assert "synthetic" in (TRACES / "README.md").read_text().lower()
    assert "not recorded on a" in (TRACES / "README.md").read_text()


def test_csv_and_rsi_log_hold_the_same_moves():
    a = measure(read_trace(TRACES / "thesis_initial.csv"))
    b = measure(read_trace(TRACES / "thesis_initial_rsi.log"))
    assert len(a.moves) == len(b.moves) == 2
    for x, y in zip(a.moves, b.moves, strict=True):
        assert (x.first, x.last) == (y.first, y.last)
        assert x.energy_j == pytest.approx(y.energy_j, rel=1e-6)
    assert a.moves[0].duration_s == pytest.approx(1.2, abs=0.02)
    assert np.abs(a.moves[0].start_deg - START).max() < 0.01
    assert np.abs(a.moves[0].end_deg - HOME).max() < 0.01


@pytest.mark.parametrize("name, via", [("thesis_initial.csv", None), ("thesis_adjusted.csv", ADJUSTED)])
def test_measured_energy_matches_the_model(name, via):
    move = measure(read_trace(TRACES / name)).moves[0]
    sim = simulate(build_dynamics(friction=False), START, HOME, via_deg=via, duration=1.2)  # traces: rigid
    # the model sums over dt = t_e / N (thesis convention), the measurement over the 4 ms step
    scale = 0.004 / sim.energy_dt_s if hasattr(sim, "energy_dt_s") else 1.0
    for model, value in sim.energies.items():
        if model == "grid":  # a trace alone has the power models only
            continue
        assert move.energy_j[model] == pytest.approx(value * scale, rel=0.01), model


def test_measured_saving_is_the_thesis_saving():
    plain = measure(read_trace(TRACES / "thesis_initial.csv")).moves[0].energy_j["dc-bus"]
    adjusted = measure(read_trace(TRACES / "thesis_adjusted.csv")).moves[0].energy_j["dc-bus"]
    assert 1 - adjusted / plain == pytest.approx(0.117, abs=0.005)  # domain.md section 6: 11.7 %


KUKA = TRACES / "kuka"


def test_kuka_trace_pair_of_the_thesis_cell():
    """The KUKA.Trace pair (samples/traces/make_kuka_trace.py, a stand-in robot): the flagged
    move of KlebenSeitenwand at line 78 before, the via (76) and the move (85) after."""
    from krlopt.measure.load import load_measurement

    assert "thesis_before" in (TRACES / "README.md").read_text()
    before = load_measurement(KUKA / "thesis_before")
    after = load_measurement(KUKA / "thesis_after_PROG.TXT")
    assert [m.line for m in before.moves] == [78] and [m.line for m in after.moves] == [76, 85]
    move = before.moves[0]
    assert np.abs(move.start_deg - START).max() < 0.01 and np.abs(move.end_deg - HOME).max() < 0.01
    # the stand-in's trapezoid (1.207 s) plus its 100 ms setpoint filter
    assert move.planned_duration_s == pytest.approx(1.207, abs=1e-3)
    assert move.duration_s == pytest.approx(1.307, abs=0.02)
    assert before.recording.robot_type == "#KR210R2700_2 C4 FLR" and not before.warnings
