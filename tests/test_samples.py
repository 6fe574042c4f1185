"""The sample cells are what the issue describes: CRLF pendant files whose Cartesian points
come back, through inverse kinematics with their stored S/T, at the thesis' axis values."""

import numpy as np
import pytest

from krlopt.krl import load_config, parse_program
from krlopt.robot.description import load_robot
from krlopt.robot.kinematics import Pose, inverse
from tests.conftest import SAMPLES

THESIS = SAMPLES / "kleben_seitenwand"
LAST_PROCESS_POINT = [-53.8, -70.34, 98.82, -69.87, -58.7, 55.7]  # domain.md section 5
HOME = [-7.61, -119.27, 88.49, 10.27, 32.41, -10.19]
PRE_POSITION = [-14.83, -105.81, 136.16, -27.67, -33.44, 22.89]


def _axes(decl):
    return [decl.value.number(f"A{i}") for i in range(1, 7)]


def test_thesis_cell_files_are_crlf_pendant_files():
    for name in ("KlebenSeitenwand.src", "KlebenSeitenwand.dat", "$config.dat"):
        raw = (THESIS / name).read_bytes()
        assert raw.count(b"\n") == raw.count(b"\r\n") > 5, name
    assert b"%{PE}" in (THESIS / "KlebenSeitenwand.src").read_bytes()


def test_thesis_cell_points():
    program = parse_program(THESIS / "KlebenSeitenwand.src", THESIS / "KlebenSeitenwand.dat")
    assert _axes(program.find_point("XHOME")) == pytest.approx(HOME)
    assert _axes(program.find_point("XP1")) == pytest.approx(PRE_POSITION)
    last = program.find_point("XP6").value
    assert last.number("S") == 6  # elbow up, A5 < 0 (domain.md section 2)
    assert last.number("T") == 27  # A1, A2, A4, A5 negative
    pose = Pose(*(last.number(k) for k in "XYZABC"), s=6, t=27)
    axes = inverse(load_robot(), pose, s=6, t=27)
    assert np.allclose(axes, LAST_PROCESS_POINT, atol=1e-5)
    flagged = [m for m in program.motions if m.flag is not None]
    assert len(flagged) == 1
    assert flagged[0].target.upper() == "XHOME"
    assert float(flagged[0].flag.options["duration"]) == 1.2
    assert flagged[0].start.known and flagged[0].start.point.upper() == "XP6"
    kinds = [m.kind for m in program.motions]
    assert kinds == ["PTP", "PTP", "LIN", "CIRC", "LIN", "LIN", "PTP"]


def test_thesis_config_has_no_payload():
    config = load_config(THESIS / "$config.dat")
    assert config.loads[1].mass_kg == 0
    assert 1 in config.tools


def test_palletising_cell_has_payload_tool_and_base():
    config = load_config(SAMPLES / "palettieren" / "$config.dat")
    assert config.loads[2].mass_kg == pytest.approx(150.0)
    assert config.tools[2].z == pytest.approx(420.0)
    assert config.bases[1].x == pytest.approx(1800.0)
    hand = parse_program(SAMPLES / "palettieren" / "Umsetzen.src", SAMPLES / "palettieren" / "Umsetzen.dat")
    assert not hand.folds_used
    assert sum(1 for m in hand.motions if m.flag is not None) == 2
