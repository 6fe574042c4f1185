"""Relative moves (PTP_REL, LIN_REL, SPTP_REL, SLIN_REL; #BASE / #TOOL) from a known position:
where the robot is after them, in joint space. Each expected position is computed here from
the robot's forward kinematics (an axis offset adds to the axes; a Cartesian one moves the TCP
in BASE or TOOL), independently of krlopt's resolution through the IK."""

import numpy as np
import pytest

from krlopt.commands.scan import scan_paths
from krlopt.errors import KrlError
from krlopt.jointspace import resolve_end, resolve_start
from krlopt.krl.causes import Kind
from krlopt.krl.flow import MAX_SHIFTS, analyse_program
from krlopt.krl.parse import parse_program, parse_src
from krlopt.krl.tree import build_tree
from krlopt.robot.description import load_robot
from krlopt.robot.frames import frame_to_matrix
from krlopt.robot.kinematics import forward_matrix, status_turn

XP1 = [0, -90, 90, 0, 30, 0]
XP2 = [10, -80, 95, 0, 20, 0]
DAT = ("DEFDAT PROG\n"
       f"DECL E6AXIS XP1={{A1 {XP1[0]},A2 {XP1[1]},A3 {XP1[2]},A4 {XP1[3]},A5 {XP1[4]},A6 {XP1[5]}}}\n"
       f"DECL E6AXIS XP2={{A1 {XP2[0]},A2 {XP2[1]},A3 {XP2[2]},A4 {XP2[3]},A5 {XP2[4]},A6 {XP2[5]}}}\n"
       "DECL E6AXIS XP3={A1 40,A2 -70,A3 100,A4 0,A5 15,A6 0}\n"
       "DECL E6AXIS AxisRel={A2 5}\nENDDAT\n")


@pytest.fixture(scope="module")
def robot():
    return load_robot(None)


def _program(folder, body: str, dat: str = DAT):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "prog.src").write_text("DEF prog( )\n" + body.strip("\n") + "\nEND\n")
    (folder / "prog.dat").write_text(dat)
    program = parse_program(folder / "prog.src")
    return program, {m.line: m for m in program.motions}


def test_axis_offsets_add_in_joint_space(tmp_path, robot):
    program, m = _program(tmp_path, "PTP XP1\nPTP_REL {A1 10, A3 -5}\nPTP XP2\nPTP_REL AxisRel\nPTP XP3\n")
    assert m[4].start.known and m[4].start.label == "XP1 moved by {A1 10,A3 -5} (line 3)"
    start = resolve_start(robot, program, m[4], None)
    np.testing.assert_allclose(start.axes, np.add(XP1, [10, 0, -5, 0, 0, 0]))
    end, _ = resolve_end(robot, program, m[3], None)  # the relative move's own end is that too
    np.testing.assert_allclose(end.axes, start.axes)
    after = resolve_start(robot, program, m[6], None).axes
    np.testing.assert_allclose(after, np.add(XP2, [0, 5, 0, 0, 0, 0]))


def test_a_cartesian_offset_moves_the_tcp_in_base_or_in_tool(tmp_path, robot):
    program, m = _program(tmp_path, "PTP XP2\nLIN_REL {Z 100}\nPTP XP1\nLIN_REL {X 20, C 10} C_DIS #TOOL\n"
                                    "PTP XP3\nSLIN_REL {Y -50, A 5} C_SPL #BASE\nPTP XP2\n")
    before = forward_matrix(robot, XP2)
    after = resolve_start(robot, program, m[4], None).axes
    moved = forward_matrix(robot, after)
    np.testing.assert_allclose(moved[:3, 3], before[:3, 3] + [0, 0, 100], atol=1e-6)
    np.testing.assert_allclose(moved[:3, :3], before[:3, :3], atol=1e-9)
    assert status_turn(robot, after)[0] == status_turn(robot, np.array(XP2, float))[0]
    assert m[5].rel_frame == "TOOL" and m[5].approximation == "C_DIS"
    tool = resolve_start(robot, program, m[6], None).axes
    np.testing.assert_allclose(forward_matrix(robot, tool),
                               forward_matrix(robot, XP1) @ frame_to_matrix([20, 0, 0, 0, 0, 10]), atol=1e-6)
    base = forward_matrix(robot, resolve_start(robot, program, m[8], None).axes)
    xp3 = forward_matrix(robot, [40, -70, 100, 0, 15, 0])
    np.testing.assert_allclose(base[:3, 3], xp3[:3, 3] + [0, -50, 0], atol=1e-6)
    np.testing.assert_allclose(base[:3, :3], frame_to_matrix([0, 0, 0, 5, 0, 0])[:3, :3] @ xp3[:3, :3],
                               atol=1e-9)


def test_out_of_reach_stays_unknown_with_the_reason(tmp_path, robot):
    program, m = _program(tmp_path, "PTP XP1\nLIN_REL {X 5000}\nPTP XP2\n")
    assert m[4].start.known  # the flow knows it; joint space does not
    with pytest.raises(KrlError, match="relative move at line 3.*out of reach"):
        resolve_start(robot, program, m[4], None)


def test_scan_counts_a_relative_move_with_a_known_start_as_end_known(tmp_path):
    _program(tmp_path, "PTP XP1\nPTP_REL {A1 10}\nPTP XP2\nLIN_REL {Z 100}\nPTP XP3\n")
    doc = scan_paths([tmp_path], all_ptp=True)
    rows = {m["line"]: m for m in doc["programs"][0]["motions"]}
    assert rows[3]["end_known"] and rows[3]["end"] == "relative" and rows[3]["start_known"]
    assert rows[6]["start_known"] and rows[6]["start_point"] == "XP2 moved by {Z 100} (line 5)"


def test_after_an_unknown_position_the_blocker_is_that_position_s_cause(tmp_path):
    """Before: "after a relative move at line 4", which no entry lifts; the relative move only
    passes on why the position before it is not known (here a call without source)."""
    program, m = _program(tmp_path, "PTP XP1\nGripper( )\nLIN_REL {Z 100}\nPTP XP2\n")
    analyse_program(program, build_tree([tmp_path]))
    assert "after a relative move at line 4 from a position not known: after CALL Gripper()" in (
        m[5].start.reason)
    assert [(c.root().kind, c.root().subject) for c in m[5].start.causes] == [(Kind.NO_SOURCE, "Gripper")]
    doc = scan_paths([tmp_path], all_ptp=True, blockers=True)
    assert doc["blockers"][0]["hint"] == '[[call]]\nname = "Gripper"\nmoves = false\n'
    (tmp_path / "krlopt.toml").write_text(doc["blockers"][0]["hint"])
    after = {r["line"]: r for r in scan_paths([tmp_path], all_ptp=True)["programs"][0]["motions"]}
    assert after[5]["start_known"] and after[5]["start_point"] == "XP1 moved by {Z 100} (line 4)"


def test_from_the_routine_entry_the_entry_lifts_it(tmp_path, robot):
    root = tmp_path / "cell"
    root.mkdir()
    (root / "prog.src").write_text("DEF prog( )\nPTP_REL {A1 10}\nPTP XP2\nEND\n")
    (root / "prog.dat").write_text(DAT)
    program = parse_src(root / "prog.src")
    assert [c.root().kind for c in program.motions[1].start.causes] == [Kind.ENTRY]
    (root / "krlopt.toml").write_text('[[start]]\nroutine = "prog"\npoint = "XP1"\n')
    program = parse_program(root / "prog.src")
    analyse_program(program, build_tree([root]))
    start = program.motions[1].start
    assert start.known and start.point == "XP1" and len(start.relative) == 1
    np.testing.assert_allclose(resolve_start(robot, program, program.motions[1], None).axes,
                               np.add(XP1, [10, 0, 0, 0, 0, 0]))


def test_an_offset_computed_at_run_time_stays_unknown(tmp_path):
    _, m = _program(tmp_path, "PTP XP1\nxR.Z = $IN_VAL\nLIN_REL xR\nPTP XP2\n",
                              DAT.replace("ENDDAT", "DECL FRAME xR={X 0,Y 0,Z 0,A 0,B 0,C 0}\nENDDAT"))
    assert not m[5].start.known
    assert "after a relative move at line 4 by xR: xR.Z is computed at line 3" in m[5].start.reason


def test_relative_moves_in_a_loop_settle(tmp_path):
    """A loop of relative moves: positions after 1, 2, ... of them, and unknown after
    MAX_SHIFTS in a row (the analysis settles instead of running into its bound)."""
    _, m = _program(tmp_path, "PTP XP1\nLOOP\nLIN_REL {Z 10}\nENDLOOP\n")
    info = m[4].start
    assert not info.known
    assert f"more than {MAX_SHIFTS} relative moves one after the other" in info.reason
    assert "did not settle" not in info.reason
