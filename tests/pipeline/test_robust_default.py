"""#25 item 2, done when: the default `krlopt optimize` on the thesis cell is robust. It runs every
member of the robot's controller-variant set, saves in each of them, and keeps each within 2 %
of that variant's own original duration (docs/robust.md)."""

from __future__ import annotations

import json

from click.testing import CliRunner

from krlopt.cli import cli
from krlopt.motion.variants import motion_variants
from krlopt.robot.description import load_robot
from tests.conftest import SAMPLES


def test_the_default_optimize_saves_in_every_variant_within_its_own_2_percent():
    result = CliRunner().invoke(cli, ["optimize", str(SAMPLES / "kleben_seitenwand"), "--dry-run", "--format",
                                      "json", "--jobs", "1", "--no-progress"], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    (move,) = json.loads(result.stdout)["moves"]
    members = [v.name for v in motion_variants(load_robot(move["robot"]))]  # the set, default first
    assert move["status"] == "optimized" and move["variants"] == members and len(members) > 1
    assert move["saving_pct_range"][0] > 0  # every variant saves
    assert [v["name"] for v in move["variant_results"]] == members
    for v in move["variant_results"]:
        assert v["energy_optimized_j"] < v["energy_initial_j"], v
        # + 1e-4: variant_results are rounded to 4 digits (torque_directional: 1.6605 - 1.6279 s,
        # 4e-5 s over 2 % of the rounded 1.6279 s, within the rounding of the three figures)
        assert v["duration_after_s"] - v["duration_before_s"] <= 0.02 * v["duration_before_s"] + 1e-4, v
