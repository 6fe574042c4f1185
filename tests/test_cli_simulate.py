"""`krlopt simulate` through click's CliRunner: JSON contract, errors, plot, --optimize."""

import json

import pytest
from click.testing import CliRunner

from krlopt.cli import cli

pytest.importorskip("krlopt.robot.dynamics")

START = "{A1 -53.8,A2 -70.34,A3 98.82,A4 -69.87,A5 -58.7,A6 55.7}"
END = "{A1 -7.61,A2 -119.27,A3 88.49,A4 10.27,A5 32.41,A6 -10.19}"


def run(*args):
    return CliRunner().invoke(cli, ["simulate", "--start", START, "--end", END, *args])


def test_json_contract_and_reference_energy():
    res = run("--duration", "1.2", "--format", "json", "--no-friction")  # the first-wave figures
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    for key in ("energy_j", "duration_s", "samples", "speed_margin_min_deg_s"):
        assert isinstance(doc[key], (int, float))
    for key in ("energy_per_axis_j", "peak_speed_deg_s", "peak_acc_deg_s2", "peak_torque_nm"):
        assert len(doc[key]) == 6
    assert doc["samples"] == 301 and doc["duration_s"] == 1.2
    assert doc["energy_j"] == pytest.approx(2426.5, rel=0.002)
    assert doc["energies_j"]["per-axis"] == pytest.approx(2878.7, rel=0.002)
    assert sum(doc["energy_per_axis_j"]) == pytest.approx(doc["energies_j"]["per-axis"])
    # quintic peak speed 15/8 * |A5 distance| / t_e
    assert doc["peak_speed_deg_s"][4] == pytest.approx(1.875 * (32.41 + 58.7) / 1.2, rel=1e-3)


def test_energy_model_and_default_duration():
    res = run("--energy", "per-axis", "--format", "json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert doc["energy_model"] == "per-axis" and doc["energy_j"] == doc["energies_j"]["per-axis"]
    # the controller's executed motion to standstill (1.53 s plus the via's cost; the thesis' 1.2 s
    # is the same motion timed at a power threshold: README "The motion the controller runs")
    assert 1.4 < doc["duration_s"] < 1.7


def test_via_and_payload_change_the_energy():
    base = json.loads(run("--duration", "1.2", "--format", "json").stdout)["energy_j"]
    via = "{A1 -28.5,A2 -95.0,A3 93.655,A4 -29.8,A5 -13.145,A6 22.755}"
    res = run("--duration", "1.2", "--via", via, "--format", "json")
    assert res.exit_code == 0 and json.loads(res.stdout)["energy_j"] != pytest.approx(base)
    load = "{M 150,CM {X 0,Y 0,Z 200,A 0,B 0,C 0},J {X 5,Y 5,Z 5}}"
    res = run("--duration", "1.2", "--payload", load, "--format", "json")
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["energy_j"] > base


def test_optimize_reports_via_and_saving():
    res = run("--duration", "1.2", "--optimize", "--format", "json", "--no-friction")
    assert res.exit_code == 0, res.output
    opt = json.loads(res.stdout)["optimization"]
    assert opt["status"] == "optimized" and opt["energy_optimized_j"] <= 2112.0
    assert set(opt["via"]) == {f"a{i}" for i in range(1, 7)}
    assert opt["speed_margin_min_deg_s"] >= 0 and opt["optimizer"]["iterations"] > 0


def test_optimize_writes_its_via_with_the_given_cdis():
    """--cdis reaches the optimiser: the optimised via, simulated again through --via with the same
    --cdis, costs the energy --optimize reports; with another APO_DIST it costs another (the via
    was optimised for a 500 mm blend whatever --cdis said)."""
    common = ("--format", "json", "--nominal")
    res = run("--optimize", "--cdis", "300", *common)
    assert res.exit_code == 0, res.output
    opt = json.loads(res.stdout)["optimization"]
    assert opt["status"] == "optimized"
    via = "{" + ",".join(f"A{i} {opt['via'][f'a{i}']!r}" for i in range(1, 7)) + "}"
    again = {c: json.loads(run("--via", via, "--cdis", c, *common).stdout)["energy_j"]
             for c in ("300", "500")}
    assert again["300"] == pytest.approx(opt["energy_optimized_j"], rel=1e-6)
    assert again["500"] != pytest.approx(opt["energy_optimized_j"], rel=1e-4)


def test_table_and_plot(tmp_path):
    png = tmp_path / "move.png"
    res = run("--duration", "1.2", "--plot", str(png))
    assert res.exit_code == 0, res.output
    assert "dc-bus" in res.stdout and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "args",
    [
        ["--via", "{A1 0,A2 -90}"],  # missing axes
        ["--duration", "0"],
        ["--duration", "1.2", "--step", "5"],
        ["--robot", "no-such-robot"],
        ["--payload", "{CM {X 0}}"],
        ["--via", "{A1 0,A2 0,A3 0,A4 0,A5 0,A6 0}"],  # A2 0 outside [-140, -5]
        ["--vel", "0"],
    ],
)
def test_errors_exit_2_without_traceback(args):
    res = run(*args)
    assert res.exit_code == 2, res.output
    assert "Error" in res.output and "Traceback" not in res.output


def test_thesis_reproduction_from_the_command_line():
    """The thesis' optimisation (its model, per-axis, no limits) and its eq. 5.13 adjustment."""
    args = ["--duration", "1.2", "--model", "thesis2023", "--energy", "per-axis", "--optimize",
            "--no-limits", "--format", "json"]
    free = json.loads(run(*args).stdout)["optimization"]
    assert free["energy_optimized_j"] <= 1807.5  # domain.md section 6: 1807.4 J
    adjusted = json.loads(run(*args, "--adjust", "thesis").stdout)["optimization"]
    mid = [(-53.8 - 7.61) / 2, (-70.34 - 119.27) / 2, (98.82 + 88.49) / 2,
           (-69.87 + 10.27) / 2, (-58.7 + 32.41) / 2, (55.7 - 10.19) / 2]
    for i in (4, 5, 6):
        expected = (free["via"][f"a{i}"] + mid[i - 1]) / 2
        assert abs(adjusted["via"][f"a{i}"] - expected) < 0.05
    assert abs(adjusted["energy_optimized_j"] - 1858.3) < 3.0  # the thesis' adjusted point


def test_optimize_on_grid_energy_agrees_with_the_optimize_command():
    """simulate --optimize --energy grid minimises the grid energy of the executed motion, as
    `krlopt optimize --energy grid` does for the same move (before, it minimised the DC-link
    part and reported a different via); both robust by default (simulate --optimize ran the
    nominal model alone while optimize ran the variant set) and both nominal with --nominal."""
    from pathlib import Path

    sample = Path(__file__).resolve().parents[1] / "samples" / "kleben_seitenwand"
    found = {}
    for choice in ((), ("--nominal",)):
        batch = CliRunner().invoke(cli, ["optimize", str(sample), "--energy", "grid", "--dry-run",
                                         "--format", "json", *choice])
        assert batch.exit_code == 0, batch.output
        move = next(m for m in json.loads(batch.stdout)["moves"] if m["point"] == "XHOME" and m["line"] == 78)
        res = run("--optimize", "--energy", "grid", "--format", "json", *choice)
        assert res.exit_code == 0, res.output
        opt = json.loads(res.stdout)["optimization"]
        assert opt["energy_model"] == "grid"
        assert opt["energy_optimized_j"] == pytest.approx(move["energy_optimized_j"], rel=1e-5)
        assert opt["energy_initial_j"] == pytest.approx(move["energy_initial_j"], rel=1e-5)
        found[choice] = opt["energy_optimized_j"]
    assert found[()] != pytest.approx(found[("--nominal",)], rel=1e-3)  # the choice is honoured


NEXT = "{A1 -14.83,A2 -105.81,A3 136.16,A4 -27.67,A5 -33.44,A6 22.89}"


def test_a_blended_end_runs_until_the_next_motion_starts():
    """--end-blend with --next: duration_s until the next motion starts, the first sample the
    two-motion program's next segment commands (krlopt.motion.timing); without --next: to
    standstill, and when the next motion would start."""
    import numpy as np

    from krlopt.motion.base import Approximation, PtpSegment
    from krlopt.motion.controller import ControllerMotion
    from krlopt.robot.dynamics import build_dynamics
    from tests.thesis import END as HOME
    from tests.thesis import START as A

    res = run("--no-via", "--end-blend", "C_PTP=10", "--next", NEXT, "--nominal", "--format", "json")
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert doc["duration_kind"] == "to_next_motion"
    assert doc["duration_s"] == doc["next_motion_start_s"] < doc["duration_to_standstill_s"] - 0.3
    dyn = build_dynamics()
    nxt = np.array([-14.83, -105.81, 136.16, -27.67, -33.44, 22.89])
    two = ControllerMotion.from_description(dyn.desc).run(
        dyn, A, [PtpSegment(HOME, approx=Approximation("cptp", 10.0)), PtpSegment(nxt)])
    starts = float(two.t[np.flatnonzero(two.segment == 1)[0]])
    assert starts - 0.004 < doc["duration_s"] <= starts + 1e-9
    alone = json.loads(run("--no-via", "--end-blend", "C_PTP=10", "--nominal", "--format", "json").stdout)
    assert alone["duration_kind"] == "to_standstill"
    assert alone["duration_s"] == alone["duration_to_standstill_s"] == doc["duration_to_standstill_s"]
    assert alone["next_motion_start_s"] == pytest.approx(doc["next_motion_start_s"])
    exact = json.loads(run("--no-via", "--nominal", "--format", "json").stdout)
    assert exact["duration_kind"] == "to_standstill" and exact["next_motion_start_s"] is None
    assert exact["duration_s"] == doc["duration_to_standstill_s"]


@pytest.mark.parametrize("args, message", [
    (["--next", NEXT], "--next needs --end-blend"),
    (["--end-blend", "C_LIN"], "C_PTP, C_DIS or C_VEL"),
    (["--end-blend", "C_PTP=-3"], "must be positive"),
    (["--end-blend", "C_DIS", "--motion", "polynomial"], "needs the controller motion"),
])
def test_end_blend_usage_errors(args, message):
    res = run("--no-via", *args)
    assert res.exit_code == 2 and message in res.output, res.output
