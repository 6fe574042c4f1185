"""Geometric operator targets of constants (``$NULLFRAME``, ``BASE_DATA[2] : XQ``, ``A : B``):
the frames composed left to right are where the move ends, and the next move starts there.
The expected axes are chosen first and the points written from the robot's forward
kinematics, so the check does not go through krlopt's own composition or IK."""

import numpy as np
import pytest

from krlopt.errors import KrlError
from krlopt.jointspace import resolve_end, resolve_start
from krlopt.krl.causes import Kind
from krlopt.krl.config import load_config
from krlopt.krl.flow import analyse_program
from krlopt.krl.parse import parse_program
from krlopt.krl.tree import build_tree
from krlopt.robot.description import load_robot
from krlopt.robot.frames import frame_to_matrix, invert, matrix_to_frame
from krlopt.robot.kinematics import forward_matrix, status_turn

J = np.array([10.0, -80.0, 95.0, 5.0, 30.0, 15.0])  # where the composed target puts the robot
XP1 = np.array([0.0, -90.0, 90.0, 0.0, 30.0, 0.0])
TOOL1 = (0.0, 0.0, 200.0, 0.0, 0.0, 0.0)
BASE2 = (1000.0, 0.0, 600.0, 30.0, 0.0, 0.0)


def _agg(values, st=None) -> str:
    text = ",".join(f"{k} {v:.6f}" for k, v in zip("XYZABC", values, strict=True))
    return "{" + text + (f",S {st[0]},T {st[1]}" if st else "") + "}"


@pytest.fixture(scope="module")
def robot():
    return load_robot(None)


def _cell(root, robot, body: str):
    """prog.src with ``body``; XQ = BASE_DATA[2]^-1 · TCP(J) with J's Status and Turn, so that
    BASE_DATA[2] : XQ (in the robot's base) is the TCP at J; XB = the TCP at J in BASE_DATA[2]."""
    root.mkdir(parents=True, exist_ok=True)
    tcp = forward_matrix(robot, J, tool=frame_to_matrix(TOOL1))
    xq = matrix_to_frame(invert(frame_to_matrix(BASE2)) @ tcp)
    st = status_turn(robot, J)
    (root / "prog.src").write_text("DEF prog( )\n" + body.strip("\n") + "\nEND\n")
    (root / "prog.dat").write_text(
        "DEFDAT PROG\nDECL E6AXIS XP1={A1 0,A2 -90,A3 90,A4 0,A5 30,A6 0}\n"
        f"DECL E6POS XQ={_agg(xq, st)}\nDECL FRAME XNULL={{X 0,Y 0,Z 0,A 0,B 0,C 0}}\n"
        "DECL E6AXIS XAX={A1 1,A2 -90,A3 90,A4 0,A5 30,A6 0}\nENDDAT\n")
    (root / "$config.dat").write_text(
        "DEFDAT $CONFIG\nDECL FRAME BASE_DATA[32]\nBASE_DATA[1]={X 0,Y 0,Z 0,A 0,B 0,C 0}\n"
        f"BASE_DATA[2]={_agg(BASE2)}\nDECL FRAME TOOL_DATA[16]\nTOOL_DATA[1]={_agg(TOOL1)}\n"
        f"BASE_DATA[3]={_agg(matrix_to_frame(tcp))}\nENDDAT\n")
    program = parse_program(root / "prog.src")
    program.tree = build_tree([root])  # as scan does: the tree's $config.dat holds BASE_DATA
    analyse_program(program, program.tree)
    return program, {m.line: m for m in program.motions}, load_config(root / "$config.dat")


def test_a_composition_of_constants_is_where_the_move_ends(tmp_path, robot):
    program, m, config = _cell(tmp_path, robot, "$TOOL = TOOL_DATA[1]\n$BASE = BASE_DATA[1]\nPTP XP1\n"
                                               "PTP BASE_DATA[2] : XQ\nPTP XP1\n")
    assert m[5].target_value.kind == "composed"
    end, _ = resolve_end(robot, program, m[5], config)
    np.testing.assert_allclose(end.axes, J, atol=1e-6)
    assert m[6].start.known and m[6].start.label == "BASE_DATA[2] : XQ"
    np.testing.assert_allclose(resolve_start(robot, program, m[6], config).axes, J, atol=1e-6)


def test_a_variable_assigned_a_composition_and_nullframe_operands(tmp_path, robot):
    body = ("$TOOL = TOOL_DATA[1]\nPTP XP1\nxT = BASE_DATA[2] : XQ : $NULLFRAME\nPTP xT\n"
            "PTP XP1\nPTP $NULLFRAME : BASE_DATA[2] : XNULL : XQ\nPTP XP1\n")
    program, m, config = _cell(tmp_path, robot, body)
    np.testing.assert_allclose(resolve_end(robot, program, m[5], config)[0].axes, J, atol=1e-6)
    np.testing.assert_allclose(resolve_start(robot, program, m[8], config).axes, J, atol=1e-6)


def test_nullframe_is_the_base_origin_and_without_status_needs_a_near_position(tmp_path, robot):
    """PTP $NULLFRAME in BASE_DATA[3] (the TCP at J): the TCP goes to that base's origin. A
    FRAME has no Status and Turn: alone it is ambiguous; near a position (the move's start, as
    optimize resolves it) it is J, and the next move starts there."""
    program, m, config = _cell(tmp_path, robot, "$TOOL = TOOL_DATA[1]\n$BASE = BASE_DATA[3]\nPTP XP1\n"
                                               "PTP $NULLFRAME\nPTP XP1\n")
    assert m[5].target_value.kind == "composed" and not m[5].start.causes
    with pytest.raises(KrlError, match="solutions"):
        resolve_end(robot, program, m[5], config)
    end, _ = resolve_end(robot, program, m[5], config, near=J + 3.0)
    np.testing.assert_allclose(end.axes, J, atol=1e-6)
    start = resolve_start(robot, program, m[6], config)  # near where PTP $NULLFRAME started (XP1)
    np.testing.assert_allclose(start.axes, resolve_end(robot, program, m[5], config, near=XP1)[0].axes)
    np.testing.assert_allclose(start.axes, J, atol=1e-6)


def test_an_operand_computed_at_run_time_stays_an_expression(tmp_path, robot):
    body = "PTP XP1\nPTP $NULLFRAME : offsets[i]\nPTP XP1\nPTP XQ : lf.a\nPTP XP1\n"
    _, m, _ = _cell(tmp_path, robot, body)
    assert [c.kind for c in m[4].start.causes] == [Kind.EXPRESSION_TARGET]
    assert [c.kind for c in m[6].start.causes] == [Kind.EXPRESSION_TARGET]


def test_an_axis_point_in_a_frame_expression_is_an_error_of_that_move(tmp_path, robot):
    program, m, config = _cell(tmp_path, robot, "PTP XP1\nPTP BASE_DATA[2] : XAX\nPTP XP1\n")
    with pytest.raises(KrlError, match="XAX in the frame expression is an axis point"):
        resolve_end(robot, program, m[3], config)


def test_a_computed_tool_is_not_taken_for_the_plain_one(tmp_path, robot):
    """$TOOL = TOOL_DATA[1] : xOffset: before, the prefix TOOL_DATA[1] was taken as the tool
    (the Cartesian point then resolved with the wrong TCP). Axis points do not need the tool."""
    program, m, config = _cell(tmp_path, robot, "$TOOL = TOOL_DATA[1]\n$BASE = BASE_DATA[2]\nPTP XQ\n"
                                               "$TOOL = TOOL_DATA[1] : XNULL\nPTP XQ\nPTP XP1\n")
    np.testing.assert_allclose(resolve_end(robot, program, m[4], config)[0].axes, J, atol=1e-6)
    with pytest.raises(KrlError, match=r"\$TOOL = TOOL_DATA\[1\] : XNULL before it: a frame computed"):
        resolve_end(robot, program, m[6], config)
    assert resolve_end(robot, program, m[7], config)[0].source == "axis"
