"""A Dask LocalCluster runs the same batch as --jobs 1: byte-identical programs, same report."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from krlopt.cli import cli
from tests.conftest import SAMPLES, tree_hash

distributed = pytest.importorskip("distributed", reason="Dask distributed is not installed")


def _moves(stdout: str) -> list[dict]:
    moves = json.loads(stdout)["moves"]
    for move in moves:
        move.pop("optimizer", None)  # wall time differs from run to run
    return moves


def test_dask_run_equals_local_run(tmp_path):
    local, remote = tmp_path / "local", tmp_path / "dask"
    runner = CliRunner()
    base = [str(SAMPLES / "kleben_seitenwand"), str(SAMPLES / "palettieren")]
    one = runner.invoke(cli, ["optimize", *base, "-o", str(local), "--jobs", "1", "--format", "json",
                              "--report", str(tmp_path / "local.csv"), "--no-progress"])
    assert one.exit_code == 0, one.output
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        two = runner.invoke(cli, ["optimize", *base, "-o", str(remote), "--scheduler",
                                  cluster.scheduler_address, "--format", "json",
                                  "--report", str(tmp_path / "dask.csv"), "--no-progress"])
    assert two.exit_code == 0, two.output
    assert tree_hash(local) == tree_hash(remote)
    assert _moves(one.stdout) == _moves(two.stdout)
    assert _rows(tmp_path / "local.csv") == _rows(tmp_path / "dask.csv")


def _rows(path) -> list[dict]:
    """The report's rows without the columns that differ from run to run (wall time)."""
    import csv

    with open(path, encoding="utf-8-sig", newline="") as f:
        return [{k: v for k, v in row.items() if k != "optimizer_wall_s"} for row in csv.DictReader(f)]


def test_unreachable_scheduler_is_a_clear_error(tmp_path):
    result = CliRunner().invoke(cli, ["optimize", str(SAMPLES / "kleben_seitenwand"), "-o",
                                      str(tmp_path / "o"), "--scheduler", "tcp://127.0.0.1:9"])
    assert result.exit_code == 2
    assert "Dask scheduler" in result.output
