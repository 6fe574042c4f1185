"""`krlopt measure` through click: the JSON contract, exit codes, --compare and --plot."""

import json

import pytest
from click.testing import CliRunner

from krlopt.cli import cli
from tests.measure import synthetic

THESIS_START = "{A1 -53.8,A2 -70.34,A3 98.82,A4 -69.87,A5 -58.7,A6 55.7}"
THESIS_END = "{A1 -7.61,A2 -119.27,A3 88.49,A4 10.27,A5 32.41,A6 -10.19}"


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    path = tmp_path_factory.mktemp("measure") / "trace.log"
    synthetic.write_rsi(path, *synthetic.recording(seed=3))
    return path


def _run(*args):
    return CliRunner().invoke(cli, ["measure", *map(str, args)])


def test_json_shape(log):
    result = _run(log, "--format", "json")
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert len(doc["moves"]) == 4
    for move in doc["moves"]:
        assert {"start_s", "end_s", "duration_s", "energy_j"} <= move.keys()
        assert set(move["energy_j"]) == {"dc-bus", "per-axis", "regen"}
        assert all(isinstance(v, float) for v in move["energy_j"].values())
        assert move["duration_s"] == pytest.approx(move["end_s"] - move["start_s"])


def test_table_and_threshold(log):
    result = _run(log)
    assert result.exit_code == 0 and "dc-bus_J" in result.stdout
    high = json.loads(_run(log, "--format", "json", "--threshold", "1000").stdout)
    assert len(high["moves"]) == 2  # only moves 3 and 4 peak above 1 kW summed |power|


def test_compare_reproduces_the_reference_simulation(log, tmp_path):
    png = tmp_path / "p.png"
    result = _run(log, "--format", "json", "--compare", THESIS_START, THESIS_END, "--move", "2",
                  "--duration", "1.2", "--plot", png, "--no-friction")  # the first-wave figures
    assert result.exit_code == 0, result.output
    cmp = json.loads(result.stdout)["compare"]
    assert cmp["move"] == 2 and cmp["matched_by"] == "number"
    assert cmp["simulated_j"]["dc-bus"] == pytest.approx(2426.5, abs=1.0)  # domain.md section 6
    assert cmp["simulated_j"]["per-axis"] == pytest.approx(2878.7, abs=1.0)
    measured = cmp["measured_j"]["dc-bus"]
    assert cmp["error_pct"]["dc-bus"] == pytest.approx((2426.5 - measured) / measured * 100, rel=1e-3)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_compare_matches_by_pose_by_default(log):
    doc = json.loads(_run(log, "--format", "json", "--compare", THESIS_START, THESIS_END).stdout)
    assert doc["compare"]["move"] == 2 and doc["compare"]["matched_by"] == "pose"
    assert doc["compare"]["pose_error_deg"] < 0.1
    # the default model is the controller's motion (what optimize forecasts): it sets its duration
    assert doc["compare"]["motion"] == "controller"
    assert doc["compare"]["simulated_duration_s"] == pytest.approx(1.528, abs=0.005)  # README, to standstill
    assert doc["compare"]["simulated_j"]["dc-bus"] == pytest.approx(2558.1, abs=0.5)  # README's first command
    # the polynomial runs for the matched move's measured duration
    poly = json.loads(_run(log, "--format", "json", "--compare", THESIS_START, THESIS_END,
                           "--motion", "polynomial").stdout)["compare"]
    assert poly["motion"] == "polynomial"
    assert poly["simulated_duration_s"] == pytest.approx(doc["moves"][1]["duration_s"], abs=0.005)


def test_bad_log_is_one_error_line_exit_2(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("time_s,a1,a2,a3,a4,a5,a6,tau1,tau2,tau3,tau4,tau5,tau6\n0,0,0,0,0,0,0,0,0,0,0,0,0\n"
                    "0,0,0,0,0,0,0,0,0,0,0,0,0\n")
    result = _run(path)
    assert result.exit_code == 2
    assert f"Error: {path}:3:" in result.stderr and "Traceback" not in result.output


def test_usage_errors(log, tmp_path):
    assert _run(log, "--move", "2").exit_code == 2
    assert _run(log, "--compare", "{A1 0}", THESIS_END).exit_code == 2
    result = _run(log, "--compare", THESIS_START, THESIS_END, "--move", "9")
    assert result.exit_code == 2 and "move 9" in result.stderr
    assert _run(tmp_path / "missing.log").exit_code == 2


def test_compare_through_a_via_point(log):
    via = "{A1 -25.0007,A2 -96.0711,A3 98.82,A4 -9.765,A5 -30.4636,A6 6.2825}"  # the thesis' adjusted point
    result = _run(log, "--format", "json", "--compare", THESIS_START, THESIS_END, "--via", via,
                  "--duration", "1.2", "--no-friction")
    assert result.exit_code == 0, result.output
    cmp = json.loads(result.stdout)["compare"]
    assert cmp["simulated_j"]["dc-bus"] == pytest.approx(2143.7, abs=1.0)  # domain.md section 6
    assert cmp["via_deg"][3] == pytest.approx(-9.765)
    assert _run(log, "--via", via).exit_code == 2


def test_compare_reports_the_friction_share_and_the_grid_energy(log):
    result = _run(log, "--format", "json", "--compare", THESIS_START, THESIS_END, "--move", "2",
                  "--duration", "1.2", "--energy", "grid")
    assert result.exit_code == 0, result.output
    cmp = json.loads(result.stdout)["compare"]
    assert cmp["energy_model"] == "grid"
    assert cmp["friction_j"] > 0
    assert cmp["friction_share_pct"] == pytest.approx(100 * cmp["friction_j"] / cmp["simulated_j"]["dc-bus"])
    assert cmp["friction_measured_share_pct"] == pytest.approx(
        100 * cmp["friction_measured_j"] / cmp["measured_j"]["dc-bus"])
    # no move is free at the grid: at least the holding power over the measured move
    assert cmp["measured_j"]["grid"] > cmp["measured_j"]["dc-bus"]
    off = json.loads(_run(log, "--format", "json", "--compare", THESIS_START, THESIS_END, "--move", "2",
                          "--duration", "1.2", "--no-friction").stdout)["compare"]
    assert off["friction_j"] == 0.0
    assert cmp["simulated_j"]["dc-bus"] - off["simulated_j"]["dc-bus"] <= cmp["friction_j"] + 1e-6
    text = _run(log, "--compare", THESIS_START, THESIS_END, "--move", "2", "--duration", "1.2").stdout
    assert "friction:" in text


ELSEWHERE_START = "{A1 10,A2 -80,A3 60,A4 0,A5 20,A6 0}"
ELSEWHERE_END = "{A1 40,A2 -60,A3 80,A4 30,A5 -20,A6 40}"


def test_compare_with_poses_not_in_the_trace_is_an_error_naming_the_closest_move(log):
    """#24 defect 8: poses far from every recorded move were compared with the closest one."""
    for extra in ((), ("--duration", "1.2")):
        result = _run(log, "--compare", ELSEWHERE_START, ELSEWHERE_END, *extra)
        assert result.exit_code == 2, result.output
        assert "closest" in result.output and "move " in result.output and "deg" in result.output
    # an explicit --move still compares (the user said which)
    assert _run(log, "--compare", ELSEWHERE_START, ELSEWHERE_END, "--move", "1").exit_code == 0
    # within the tolerance it compares as before
    assert _run(log, "--compare", THESIS_START, THESIS_END).exit_code == 0


def test_a_move_without_energy_and_power_is_not_a_move():
    """#24 defect 8: a segment with 0 J and 0 W peak (nothing moved) is never matched."""
    import numpy as np

    from krlopt.errors import KrlDataError
    from krlopt.measure.compare import pick_move
    from krlopt.measure.measure import MeasuredMove, Measurement

    def move(number, start, end, energy):
        return MeasuredMove(number, 0, 1, 0.0, 1.0, {"dc-bus": energy, "per-axis": energy, "regen": energy},
                            np.zeros(6), energy, np.asarray(start, float), np.asarray(end, float))

    a, b = np.zeros(6), np.full(6, 10.0)
    empty = move(1, a, a, 0.0)
    real = move(2, a + 0.5, b, 100.0)
    measurement = Measurement("x", None, [empty, real], None)
    with pytest.raises(KrlDataError, match="closest is move 2"):
        pick_move(measurement, a, a)  # only the empty "move" sits there
    assert pick_move(measurement, a + 0.5, b)[0].number == 2
    with pytest.raises(KrlDataError, match="move 1 .*not a move"):
        pick_move(measurement, a, a, number=1)
