"""Robot description overlays (I4): a TOML naming its base and overriding tables, accepted by
load_robot / --robot everywhere."""

from __future__ import annotations

import numpy as np
import pytest

from krlopt.errors import RobotError
from krlopt.robot.description import load_robot, resolve_robot_path


def _write(path, text):
    path.write_text(text, encoding="utf-8")
    return path


def test_an_overlay_replaces_the_keys_it_names_and_keeps_the_rest(tmp_path):
    base = load_robot()
    over = load_robot(_write(tmp_path / "mine.toml", """
[overlay]
base = "kr210-r2700-2"
[motion]
acc_torque_share = 0.5
acceleration_cap_deg_s2 = [inf, inf, inf, 300.0, 300.0, 500.0]
[friction]
coulomb_nm = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
"""))
    assert over.name == "mine" and over.path == tmp_path / "mine.toml"
    assert over.raw["motion"]["acc_torque_share"] == 0.5
    assert over.raw["motion"]["jerk_deg_s3"] == base.raw["motion"]["jerk_deg_s3"]  # kept
    assert over.raw["friction"]["coulomb_nm"] == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    assert over.raw["friction"]["viscous_nms"] == base.raw["friction"]["viscous_nms"]
    assert over.raw["motion"]["variant"] == base.raw["motion"]["variant"]  # lists: the base's unless given
    np.testing.assert_array_equal(over.torque_nm, base.torque_nm)
    from krlopt.motion.controller import motion_parameters

    assert motion_parameters(over).acc_torque_share == 0.5


def test_a_base_given_as_a_file_is_found_relative_to_the_overlay_and_lists_are_replaced(tmp_path):
    sub = tmp_path / "cells"
    sub.mkdir()
    base_copy = _write(tmp_path / "base.toml", resolve_robot_path(None).read_text(encoding="utf-8"))
    over = load_robot(_write(sub / "cal.toml", """
name = "cell 4 robot"
[overlay]
base = "../base.toml"
[motion]
variant = []
"""))
    assert over.name == "cell 4 robot" and over.raw["overlay"]["base_file"] == str(base_copy.resolve())
    from krlopt.motion.variants import variant_names

    assert variant_names(over) == ["default"]


def test_an_overlay_on_an_overlay_and_one_that_leads_back_to_itself(tmp_path):
    _write(tmp_path / "a.toml", '[overlay]\nbase = "kr210-r2700-2"\n[motion]\nacc_torque_share = 0.3\n')
    two = load_robot(_write(tmp_path / "b.toml", '[overlay]\nbase = "a.toml"\n[motion]\nblend = "replan"\n'))
    assert two.raw["motion"]["acc_torque_share"] == 0.3 and two.raw["motion"]["blend"] == "replan"
    _write(tmp_path / "c.toml", '[overlay]\nbase = "d.toml"\n')
    _write(tmp_path / "d.toml", '[overlay]\nbase = "c.toml"\n')
    with pytest.raises(RobotError, match="leads back to itself"):
        load_robot(tmp_path / "c.toml")
    with pytest.raises(RobotError, match="base must name"):
        load_robot(_write(tmp_path / "e.toml", "[overlay]\nbase = 3\n"))


def test_simulate_takes_an_overlay_as_robot(tmp_path):
    """--robot FILE: the overlay's constants change the simulated motion (CLI, as every command)."""
    import json

    from click.testing import CliRunner

    from krlopt.cli import cli

    over = _write(tmp_path / "slow.toml",
                  '[overlay]\nbase = "kr210-r2700-2"\n[motion]\nacc_torque_share = 0.2\n')
    args = ["simulate", "--start", "{A1 -53.8,A2 -70.34,A3 98.82,A4 -69.87,A5 -58.7,A6 55.7}",
            "--end", "{A1 -7.61,A2 -119.27,A3 88.49,A4 10.27,A5 32.41,A6 -10.19}", "--no-via",
            "--format", "json"]
    base = CliRunner().invoke(cli, args)
    slow = CliRunner().invoke(cli, args + ["--robot", str(over)])
    assert base.exit_code == 0 and slow.exit_code == 0, base.output + slow.output
    d0, d1 = (json.loads(r.output)["duration_s"] for r in (base, slow))
    assert d1 > d0 + 0.1  # half the torque share: clearly slower
