"""The review of a backup tree uses the robot its machine data describe, as optimize does."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from krlopt.batch import run_batch
from krlopt.pipeline import Settings
from krlopt.report.review import collect_review

from ..conftest import ROOT, SAMPLES

BACKUP = ROOT / "tests" / "backup" / "data" / "kr210"


def jerk_tree(root: Path) -> Path:
    """The thesis cell in a backup whose machine data lower axis 2's jerk to 2000 deg/s^3."""
    tree = root / "robot1"
    shutil.copytree(BACKUP, tree)
    program = tree / "KRC" / "R1" / "Program"
    program.mkdir()
    for f in (SAMPLES / "kleben_seitenwand").iterdir():
        shutil.copy2(f, program / f.name)
    machine = tree / "KRC" / "R1" / "Mada" / "$machine.dat"
    text = machine.read_text(encoding="latin-1")
    assert "$AXIS_JERK[2]=6491.0" in text
    machine.write_text(text.replace("$AXIS_JERK[2]=6491.0", "$AXIS_JERK[2]=2000"), encoding="latin-1")
    return tree


@pytest.fixture(scope="module")
def optimised(tmp_path_factory):
    root = tmp_path_factory.mktemp("jerk")
    tree, out = jerk_tree(root), root / "out"
    # nominal on both sides (here and the review below): with A2's jerk at 2000 the robust set finds
    # no via within every variant's own budget ("unchanged"), so there would be no figures to compare
    batch = run_batch([tree], out, Settings(nominal=True), n_jobs=1, progress=False)
    (move,) = [m for m in batch.moves if m.status == "optimized"]
    return tree, out, move


def test_review_shows_optimizes_figures_for_a_backup_with_its_own_jerk(optimised):
    tree, out, opt = optimised
    # the backup's jerk changes the move's figures (a default robot gives 2558.1 -> 2105.2 J)
    assert opt.robot.startswith("kr210-r2700-2 (backup:")
    data = collect_review(tree, out, Settings(nominal=True), tradeoff=())
    (move,) = data.moves
    assert move.energy_before_j == pytest.approx(opt.energy_initial_j, abs=0.05)
    assert move.energy_after_j == pytest.approx(opt.energy_optimized_j, abs=0.05)
    assert move.duration_before_s == pytest.approx(opt.duration_before_s, abs=1e-3)
    assert not [n for n in move.notes if "differs from the pipeline" in n]
    assert "backup" in data.meta["robot"]
