"""Per optimised move the original program is run once on the report's grid: the optimiser's
evaluation gives the report's "before", the TCP deviation's reference and the cell's check."""

from __future__ import annotations

import json

from click.testing import CliRunner

from krlopt.cli import cli
from krlopt.motion.controller import ControllerMotion
from tests.conftest import SAMPLES


def test_the_original_runs_once_on_the_fine_grid(tmp_path, monkeypatch):
    calls = []
    real = ControllerMotion.run

    def counting(self, dyn, start_deg, segments, tool=None, step=0.004):
        calls.append((len(segments), round(step, 9)))
        return real(self, dyn, start_deg, segments, tool=tool, step=step)

    monkeypatch.setattr(ControllerMotion, "run", counting)
    args = ["optimize", str(SAMPLES / "kleben_seitenwand"), "-o", str(tmp_path / "out"), "--format", "json",
            "--jobs", "1", "--no-progress", "--max-deviation", "400",
            "--nominal"]  # one model: the robust run evaluates the original once per variant
    result = CliRunner().invoke(cli, args, catch_exceptions=False)
    assert result.exit_code == 0, result.output
    (move,) = json.loads(result.stdout)["moves"]
    assert move["status"] == "optimized"
    # the original (one segment) on the 4 ms grid: once; on the search's 8 ms grid: once
    assert calls.count((1, 0.004)) == 1 and calls.count((1, 0.008)) == 1
