"""The calibration tests' robot: tools/synthetic_robot.py (structurally unlike krlopt's model)
running the sample program samples/traces/calibration/Kalibrierung.src."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import SAMPLES

PROGRAM = SAMPLES / "traces" / "calibration" / "Kalibrierung.src"
POSES = {  # the program's poses (its .dat), controller deg
    "HOME": [-7.61, -119.27, 88.49, 10.27, 32.41, -10.19],
    "START": [-53.8, -70.34, 98.82, -69.87, -58.7, 55.7],
    "WRIST": [-30.0, -95.0, 110.0, 60.0, 50.0, -100.0],
    "P1": [-14.83, -105.81, 136.16, -27.67, -33.44, 22.89],
}
POSES = {k: np.array(v) for k, v in POSES.items()}


def program_moves():
    """The program as the synthetic robot runs it (its motions, VEL/ACC 100 %, PDAT1's C_DIS 1000)."""
    from tools.synthetic_robot import Move

    return [Move(POSES["START"]), Move(POSES["WRIST"]), Move(POSES["P1"], blend=("cdis", 1000.0)),
            Move(POSES["HOME"])]


@pytest.fixture(scope="session")
def robot():
    from tools.synthetic_robot import SyntheticRobot

    return SyntheticRobot()


@pytest.fixture(scope="session")
def recording_csv(robot, tmp_path_factory):
    from tools.synthetic_robot import write_csv

    path = tmp_path_factory.mktemp("calib") / "kalibrierung.csv"
    write_csv(path, robot.run(POSES["HOME"], program_moves()))
    return path


def run_calibrate(trace, out, *extra):
    from click.testing import CliRunner

    from krlopt.cli import cli

    result = CliRunner().invoke(cli, ["calibrate", str(trace), "--program", str(PROGRAM), "-o", str(out),
                                      "--format", "json", *extra])
    return result


def calibrated_on(robot, folder, name):
    """The overlay `calibrate` fits to one recording of the program on ``robot`` (a
    tools.synthetic_robot.SyntheticRobot), written as CSV into ``folder``: (toml path, JSON)."""
    import json

    from tools.synthetic_robot import write_csv

    write_csv(folder / f"{name}.csv", robot.run(POSES["HOME"], program_moves()))
    result = run_calibrate(folder / f"{name}.csv", folder / "robot.toml")
    assert result.exit_code == 0, result.output
    return folder / "robot.toml", json.loads(result.output)


def synthetic_robot_fixtures(name, **constants):
    """The module fixtures ``{name}_robot`` (a tools.synthetic_robot.SyntheticRobot with these
    RobotConstants) and ``{name}_overlay`` (:func:`calibrated_on` it): bind both in the test
    module, ``a_robot, a_overlay = synthetic_robot_fixtures("a", share_main=...)``."""

    def make_robot():
        from tools.synthetic_robot import RobotConstants, SyntheticRobot

        return SyntheticRobot(constants=RobotConstants(**constants))

    def make_overlay(request, tmp_path_factory):
        robot = request.getfixturevalue(f"{name}_robot")
        return calibrated_on(robot, tmp_path_factory.mktemp(f"calib_{name}"), name)

    return (pytest.fixture(scope="module", name=f"{name}_robot")(make_robot),
            pytest.fixture(scope="module", name=f"{name}_overlay")(make_overlay))


@pytest.fixture(scope="session")
def quick_overlay(recording_csv, tmp_path_factory):
    """The overlay fitted with the moving average + lag filter only (the choice
    the full run takes on this recording), to keep the quick tests quick."""
    import json

    out = tmp_path_factory.mktemp("calib_quick") / "robot.toml"
    result = run_calibrate(recording_csv, out, "--forms", "moving_average_lag")
    assert result.exit_code == 0, result.output
    return out, json.loads(result.output)


@pytest.fixture(scope="session")
def full_overlay(recording_csv, tmp_path_factory):
    import json

    out = tmp_path_factory.mktemp("calib_full") / "robot.toml"
    result = run_calibrate(recording_csv, out)
    assert result.exit_code == 0, result.output
    return out, json.loads(result.output)
