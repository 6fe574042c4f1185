"""`krlopt measure --program FILE --line N`: the model's figures of a move as a program has it."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from krlopt.cli import cli
from tests.conftest import SAMPLES

TRACE = SAMPLES / "traces" / "thesis_initial.csv"
PROGRAM = SAMPLES / "kleben_seitenwand" / "KlebenSeitenwand.src"


def _measure(*args):
    return CliRunner().invoke(cli, ["measure", str(TRACE), *args])


def test_flagged_move_of_the_thesis_cell_beside_its_trace():
    # the first wave's model: the polynomial for the flag's duration=1.2
    result = _measure("--program", str(PROGRAM), "--line", "78", "--format", "json", "--no-friction",
                      "--motion", "polynomial")
    assert result.exit_code == 0, result.output
    cmp = json.loads(result.stdout)["compare"]
    assert cmp["matched_by"] == "pose" and cmp["move"] == 1 and cmp["motion"] == "polynomial"
    assert cmp["simulated_duration_s"] == pytest.approx(1.2)  # the flag's duration=1.2
    assert cmp["simulated_j"]["dc-bus"] == pytest.approx(2426.5, rel=2e-3)  # domain.md section 6
    assert abs(cmp["error_pct"]["dc-bus"]) < 1.0


def test_the_default_model_is_the_forecast_optimize_gives():
    # the controller's motion of the program as written: the README's first command reports
    # 2558.1 J before (with friction); the model figures are the same here
    result = _measure("--program", str(PROGRAM), "--line", "78", "--format", "json")
    assert result.exit_code == 0, result.output
    cmp = json.loads(result.stdout)["compare"]
    assert cmp["motion"] == "controller" and cmp["matched_by"] == "pose"
    assert cmp["simulated_j"]["dc-bus"] == pytest.approx(2558.1, abs=0.5)
    assert cmp["simulated_duration_s"] == pytest.approx(1.528, abs=0.005)


def test_a_via_krlopt_wrote_runs_with_its_own_pdat(tmp_path):
    out = tmp_path / "out"
    done = CliRunner().invoke(cli, ["optimize", str(PROGRAM.parent), "-o", str(out), "--format", "json",
                                    "--no-progress"])
    assert done.exit_code == 0, done.output
    (move,) = json.loads(done.stdout)["moves"]
    line = max(i for i, text in enumerate((out / PROGRAM.name).read_text().splitlines(), 1)
               if text.strip().upper().startswith("PTP XHOME"))  # the flagged move, after the via
    result = _measure("--program", str(out / PROGRAM.name), "--line", str(line), "--format", "json")
    assert result.exit_code == 0, result.output
    cmp = json.loads(result.stdout)["compare"]
    # what optimize forecast for the written program (energy after, duration after)
    assert cmp["simulated_j"]["dc-bus"] == pytest.approx(move["energy_optimized_j"], abs=0.5)
    assert cmp["simulated_duration_s"] == pytest.approx(move["duration_after_s"], abs=0.005)


def test_a_line_without_a_motion_is_a_located_error():
    result = _measure("--program", str(PROGRAM), "--line", "3")
    assert result.exit_code == 2
    assert "KlebenSeitenwand.src:3" in result.output and "no motion statement" in result.output


def test_program_needs_line():
    result = _measure("--program", str(PROGRAM))
    assert result.exit_code == 2
    assert "--line" in result.output


def test_moves_of_the_same_duration_are_told_apart_by_pose():
    # the trace holds the thesis move (1.2 s) and a move back from HOME (1.188 s, samples/traces/
    # make_traces.py), both timed to a few ms (power timing made both 1.184 s): --duration matches
    # the one whose ends are the move's
    start = "{A1 -53.8,A2 -70.34,A3 98.82,A4 -69.87,A5 -58.7,A6 55.7}"
    end = "{A1 -7.61,A2 -119.27,A3 88.49,A4 10.27,A5 32.41,A6 -10.19}"
    doc = json.loads(_measure("--compare", start, end, "--duration", "1.2", "--format", "json").stdout)
    durations = [m["duration_s"] for m in doc["moves"]]
    assert len(durations) == 2
    assert durations == pytest.approx([1.2, 1.188], abs=0.01)
    assert doc["compare"]["matched_by"] == "duration" and doc["compare"]["move"] == 1
    assert doc["compare"]["pose_error_deg"] < 0.1
    # the reverse was recorded from the thesis end to another pose (42 deg away from the thesis
    # start): it is not the reverse move, and comparing it with one is an error (#24 defect 8)
    reverse = _measure("--compare", end, start, "--duration", "1.2")
    assert reverse.exit_code == 2 and "the closest is move 2" in reverse.output
