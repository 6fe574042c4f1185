"""The thesis cell on the controller's executed motion (issue 14, "done when"): the README's
first command saves energy at the original cycle time, --slack 0.2 saves at least as much within
+0.2 s, the written program re-run by the model agrees with the report, and the review page
shows the time change and the time-energy curve."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from krlopt.cli import cli
from krlopt.krl import parse_program
from krlopt.motion.controller import ControllerMotion
from krlopt.optimize.evaluate import evaluate, motion_energy
from krlopt.optimize.executed import MoveSpec
from krlopt.robot.dynamics import build_dynamics
from tests.conftest import SAMPLES

THESIS = SAMPLES / "kleben_seitenwand"


def _run(tmp_path, *extra):
    out = tmp_path / "out"
    # --nominal: these are the README's first-wave figures, re-run here on the nominal model alone
    result = CliRunner().invoke(cli, ["optimize", str(THESIS), "-o", str(out), "--format", "json",
                                      "--jobs", "1", "--no-progress", "--nominal", *extra],
                                catch_exceptions=False)
    assert result.exit_code == 0, result.output
    (move,) = json.loads(result.stdout)["moves"]
    return out, move


def _rerun(out, move):
    """The written program re-run here: via and its PDAT read back from the output files."""
    program = parse_program(out / "KlebenSeitenwand.src", out / "KlebenSeitenwand.dat")
    via = program.find_point("X" + move["via_name"]).value
    axes = np.array([via.number(f"A{i}") for i in range(1, 7)])
    name = "X" + move["via_name"].upper()
    via_motion = next(m for m in program.motions if m.target and m.target.upper() == name)
    pdat = program.find_point(via_motion.pdat).value
    start = np.array([move["start"][f"a{i}"] for i in range(1, 7)])
    end = np.array([move["end"][f"a{i}"] for i in range(1, 7)])
    dyn, model, spec = build_dynamics(), ControllerMotion(), MoveSpec()
    before = evaluate(dyn, model.run(dyn, start, spec.original(end)))
    after = evaluate(dyn, model.run(dyn, start, spec.rewritten(axes, end, via_motion.vel_percent,
                                                               pdat.number("ACC"))))
    return before, after


@pytest.fixture(scope="module")
def default_and_slack(tmp_path_factory):
    base = tmp_path_factory.mktemp("executed")
    return _run(base / "a"), _run(base / "b", "--slack", "0.2")


def test_default_saves_at_the_original_cycle_time(default_and_slack):
    (out, move), _ = default_and_slack
    assert move["status"] == "optimized" and move["motion"] == "controller"
    assert move["saving_j"] > 0
    assert move["time_change_s"] <= 0.02 * move["duration_before_s"] + 1e-4
    before, after = _rerun(out, move)
    assert before.motion.duration_s == pytest.approx(move["duration_before_s"], abs=1e-4)
    assert after.motion.duration_s == pytest.approx(move["duration_after_s"], abs=1e-4)
    assert motion_energy(after, "dc-bus") == pytest.approx(move["energy_optimized_j"], abs=1e-2)
    assert motion_energy(before, "dc-bus") == pytest.approx(move["energy_initial_j"], abs=1e-2)


def test_slack_buys_at_least_that_saving_within_its_time(default_and_slack):
    (_, plain), (out, slack) = default_and_slack
    assert slack["status"] == "optimized"
    assert slack["saving_j"] >= plain["saving_j"]
    assert slack["time_change_s"] <= 0.2 + 1e-4
    before, after = _rerun(out, slack)
    assert after.motion.duration_s - before.motion.duration_s <= 0.2 + 1e-9
    assert motion_energy(after, "dc-bus") == pytest.approx(slack["energy_optimized_j"], abs=1e-2)


def test_report_columns_carry_the_times(default_and_slack, tmp_path):
    (_, move), _ = default_and_slack
    report = tmp_path / "r.csv"
    result = CliRunner().invoke(cli, ["optimize", str(THESIS), "--dry-run", "--report", str(report),
                                      "--no-progress", "--jobs", "1", "--nominal"])  # as the fixture
    assert result.exit_code == 0, result.output
    assert "t change [s]" in result.output and f"{move['time_change_s']:+.3f}" in result.output
    header, row = report.read_text(encoding="utf-8-sig").splitlines()[:2]
    cells = dict(zip(header.split(","), row.split(","), strict=True))
    assert cells["motion"] == "controller"
    assert float(cells["time_change_s"]) == pytest.approx(move["time_change_s"])


def test_review_shows_time_change_and_tradeoff(default_and_slack, tmp_path):
    (out, move), _ = default_and_slack
    page = tmp_path / "review.html"
    result = CliRunner().invoke(cli, ["review", str(THESIS), str(out), "-o", str(page),
                                      "--tradeoff", "0,0.1", "--nominal"])  # the fixture's choice
    assert result.exit_code == 0, result.output
    html = page.read_text(encoding="utf-8")
    assert f"{move['time_change_s']:+.3f} s" in html
    assert "What time buys" in html and "+0.10" in html
    assert "differs from the pipeline" not in html


def test_a_lying_optimiser_on_the_controller_motion_is_not_written(tmp_path, monkeypatch):
    """The written via is re-run on the controller's motion and checked: a via that costs time
    beyond the budget is refused even when the optimiser claims a big saving."""
    import krlopt.pipeline as pipeline
    from krlopt.motion.trajectory import midpoint
    from krlopt.optimize.result import OptimizationResult, Status

    def liar(dyn, motion, start, end, spec=None, **kwargs):
        via = midpoint(start, end)
        via[0] = min(start[0], end[0])  # A1 back to its start side: a longer way round
        via[1] = max(start[1], end[1])
        return OptimizationResult(
            status=Status.OPTIMIZED, message="optimized", energy_model="dc-bus", duration_s=1.2,
            samples=301, via_deg=via, midpoint_deg=midpoint(start, end), energy_initial_j=3000.0,
            energy_optimized_j=1000.0,
            speed_margin_deg_s=1.0, acc_margin_deg_s2=None, torque_margin_nm=1.0, max_tcp_deviation_mm=0.0,
            iterations=1, evaluations=1, wall_s=0.0, starts=1, motion="controller", duration_before_s=1.2,
            duration_after_s=1.2)

    monkeypatch.setattr(pipeline, "optimize_move", liar)
    out, move = _run(tmp_path)
    assert move["status"] == "skipped" and "time budget" in move["reason"], move["reason"]
    for name in ("KlebenSeitenwand.src", "KlebenSeitenwand.dat"):
        assert (out / name).read_bytes() == (THESIS / name).read_bytes()


GLUE_CELL = """clearance_mm = {clearance}

[tool]
radius_mm = 60

[[obstacle]]
name = "glue dispenser"
box = {{ size = [500, 600, 1400], frame = [2250, 700, 700, 20, 0, 0] }}
"""


@pytest.mark.parametrize("motion", ["polynomial", "controller"])
def test_the_cell_is_a_limit_of_the_optimiser_and_the_safety_check(tmp_path, motion):
    """--cell: the clearance is one more Limit; the written via keeps it (computed here from the
    output files), and where it binds (between the free optimum's and the original's distance) it costs
    saving; a cell the original path breaks skips the move, naming the obstacle."""
    from krlopt.cell import clearance_summary, load_cell
    from krlopt.motion.base import PolynomialMotion

    def cell(name, clearance):
        path = tmp_path / f"{name}.toml"
        path.write_text(GLUE_CELL.format(clearance=clearance), encoding="utf-8")
        return path

    # the free optimum's and the original's distance to the dispenser (a 1 mm / 3000 mm cell)
    _, free = _run(tmp_path / "free", "--motion", motion, "--cell", cell("near", 1))
    _, skipped = _run(tmp_path / "far", "--motion", motion, "--cell", cell("far", 3000))
    assert skipped["status"] == "skipped" and "glue dispenser" in skipped["reason"]
    d_free, d_orig = free["min_clearance_mm"], skipped["min_clearance_mm"]
    binds = d_free < d_orig - 20
    clearance = round((d_free + d_orig) / 2) if binds else round(d_free / 2)
    cell_path = cell("mid", clearance)
    out, move = _run(tmp_path / "cell", "--motion", motion, "--cell", cell_path)
    assert move["status"] == "optimized" and move["closest_obstacle"] == "glue dispenser"
    program = parse_program(out / "KlebenSeitenwand.src", out / "KlebenSeitenwand.dat")
    via = program.find_point("X" + move["via_name"]).value
    axes = np.array([via.number(f"A{i}") for i in range(1, 7)])
    start = np.array([move["start"][f"a{i}"] for i in range(1, 7)])
    end = np.array([move["end"][f"a{i}"] for i in range(1, 7)])
    model = PolynomialMotion(move["duration_s"]) if motion == "polynomial" else ControllerMotion()
    run = model.run(build_dynamics(), start, MoveSpec().rewritten(axes, end))
    got, name = clearance_summary(load_cell(cell_path), build_dynamics().desc, run.q, None)
    assert got >= clearance - 1e-6 and name == "glue dispenser"
    assert move["min_clearance_mm"] == pytest.approx(got, abs=0.1)
    if binds:
        assert move["saving_j"] < free["saving_j"] - 1.0  # the limit binds and costs saving
