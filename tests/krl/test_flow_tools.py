"""One point name reached under two tools (or bases) is two positions: a Cartesian point is
where the TCP of the tool in force goes, so under another tool the axes differ. Paths that
reach the same Cartesian point under different tools disagree (the start is unknown, naming
both tools); under the same tool they agree; an axis point is the same position whatever the
tool. Each expectation is read off the program text by hand: which tool each path moves with."""

import numpy as np
import pytest

from krlopt.errors import KrlDataError
from krlopt.jointspace import resolve_end, resolve_start
from krlopt.krl.config import load_config
from krlopt.krl.parse import parse_program
from krlopt.krl.tree import build_tree
from krlopt.robot.description import load_robot
from krlopt.robot.frames import frame_to_matrix, matrix_to_frame
from krlopt.robot.kinematics import forward_matrix, status_turn

J = np.array([10.0, -80.0, 95.0, 5.0, 30.0, 15.0])  # P1 is the TCP of TOOL_DATA[1] at these axes
TOOL1 = (0.0, 0.0, 200.0, 0.0, 0.0, 0.0)


def _p1() -> str:
    robot = load_robot(None)
    pose = matrix_to_frame(forward_matrix(robot, J, tool=frame_to_matrix(TOOL1)))
    s, t = status_turn(robot, J)
    return "{" + ",".join(f"{k} {v:.6f}" for k, v in zip("XYZABC", pose, strict=True)) + f",S {s},T {t}}}"


DAT = """DEFDAT PROG
DECL E6POS P1=""" + _p1() + """
DECL E6POS P2={X 800,Y 200,Z 1100,A 0,B 90,C 0,S 2,T 10,E1 0,E2 0,E3 0,E4 0,E5 0,E6 0}
DECL E6AXIS XAX={A1 0,A2 -90,A3 90,A4 0,A5 30,A6 0,E1 0,E2 0,E3 0,E4 0,E5 0,E6 0}
DECL FDAT FT1={TOOL_NO 1,BASE_NO 0,IPO_FRAME #BASE}
DECL FDAT FT1B={TOOL_NO 1,BASE_NO 0,IPO_FRAME #BASE}
DECL FDAT FT2={TOOL_NO 2,BASE_NO 0,IPO_FRAME #BASE}
DECL FDAT FB1={TOOL_NO 1,BASE_NO 1,IPO_FRAME #BASE}
ENDDAT
"""
CONFIG = """DEFDAT $CONFIG
DECL FRAME TOOL_DATA[16]
TOOL_DATA[1]={X 0,Y 0,Z 200,A 0,B 0,C 0}
TOOL_DATA[2]={X 0,Y 100,Z 300,A 0,B 0,C 0}
DECL FRAME BASE_DATA[32]
BASE_DATA[1]={X 500,Y 0,Z 0,A 0,B 0,C 0}
ENDDAT
"""


def _starts(root, body: str, tree: bool = False):
    """prog.src with ``body`` (DEF is line 1, so body line k is file line k + 1), its .dat and
    a $config.dat with TOOL_DATA[1], [2] and BASE_DATA[1]; the program and its starts by line,
    analysed alone or (``tree``) with the tree."""
    root.mkdir(parents=True, exist_ok=True)
    (root / "prog.src").write_text("DEF prog( )\n" + body.strip("\n") + "\nEND\n")
    (root / "prog.dat").write_text(DAT)
    (root / "$config.dat").write_text(CONFIG)
    program = parse_program(root / "prog.src")
    if tree:
        build_tree([root], programs=[program])
    return program, {m.line: m.start for m in program.motions}


ASSIGNED = """
PTP XAX
IF $IN[1] THEN
  $TOOL = TOOL_DATA[{a}]
  PTP P1
ELSE
  $TOOL = TOOL_DATA[{b}]
  PTP P1
ENDIF
;@krlopt duration=1.2
PTP P2
"""
FDATS = """
PTP XAX
IF $IN[1] THEN
  ;FOLD PTP P1 Vel=100 % PDAT1;%{{PE}}
  FDAT_ACT={a}
  PTP P1
  ;ENDFOLD
ELSE
  ;FOLD PTP P1 Vel=100 % PDAT1;%{{PE}}
  FDAT_ACT={b}
  PTP P1
  ;ENDFOLD
ENDIF
;@krlopt duration=1.2
PTP P2
"""


@pytest.mark.parametrize("tree", [False, True])
def test_assigned_tools_that_differ_make_the_start_unknown(tmp_path, tree):
    program, s = _starts(tmp_path, ASSIGNED.format(a=1, b=2), tree)
    start = s[11]
    assert not start.known
    assert start.reason.startswith("paths disagree: ")
    assert "line 5" in start.reason and "line 8" in start.reason
    assert "TOOL_DATA[1]" in start.reason and "TOOL_DATA[2]" in start.reason
    with pytest.raises(KrlDataError, match="start not known"):
        resolve_start(load_robot(None), program, program.motions[-1], None)


@pytest.mark.parametrize("tree", [False, True])
def test_assigned_tools_that_agree_keep_the_start(tmp_path, tree):
    _, s = _starts(tmp_path, ASSIGNED.format(a=1, b=1), tree)
    assert s[11].known and s[11].point.upper() == "P1" and s[11].line in (5, 8)


def test_the_start_is_put_into_axes_with_the_tool_of_its_paths(tmp_path):
    """Under TOOL_DATA[1] the start is J (P1 was written from J's forward kinematics); under
    TOOL_DATA[2] it is other axes: the two branches of the differing case are two positions."""
    robot = load_robot(None)
    program, _ = _starts(tmp_path, ASSIGNED.format(a=1, b=1), tree=True)
    config = load_config(tmp_path / "$config.dat")
    flagged = program.motions[-1]
    assert np.allclose(resolve_start(robot, program, flagged, config).axes, J, atol=1e-6)
    program, _ = _starts(tmp_path, ASSIGNED.format(a=2, b=2), tree=True)
    other = resolve_start(robot, program, program.motions[-1], config).axes
    assert np.abs(other - J).max() > 1.0
    program, _ = _starts(tmp_path, ASSIGNED.format(a=1, b=2), tree=True)
    ends = [resolve_end(robot, program, m, config)[0].axes for m in program.motions if m.target == "P1"]
    assert np.allclose(ends[0], J, atol=1e-6) and np.allclose(ends[1], other, atol=1e-6)


@pytest.mark.parametrize("tree", [False, True])
def test_fdat_tools_and_bases(tmp_path, tree):
    _, s = _starts(tmp_path, FDATS.format(a="FT1", b="FT2"), tree)
    assert not s[15].known and "TOOL_DATA[1]" in s[15].reason and "TOOL_DATA[2]" in s[15].reason
    _, s = _starts(tmp_path, FDATS.format(a="FT1", b="FB1"), tree)  # same tool, other base
    assert not s[15].known and "BASE_DATA[1]" in s[15].reason
    _, s = _starts(tmp_path, FDATS.format(a="FT1", b="FT1B"), tree)  # two FDATs, one tool and base
    assert s[15].known and s[15].point.upper() == "P1"


@pytest.mark.parametrize("tree", [False, True])
def test_an_axis_point_is_one_position_whatever_the_tool(tmp_path, tree):
    _, s = _starts(tmp_path, ASSIGNED.format(a=1, b=2).replace("PTP P1", "PTP XAX"), tree)
    assert s[11].known and s[11].point.upper() == "XAX"
    _, s = _starts(tmp_path, FDATS.format(a="FT1", b="FT2").replace("PTP P1", "PTP XAX"), tree)
    assert s[15].known and s[15].point.upper() == "XAX"


def _end_of_flagged(tmp_path, body: str):
    """The flagged (last) motion's end in axes under the tool in force, as optimize resolves it."""
    program, _ = _starts(tmp_path, body, tree=True)
    return resolve_end(load_robot(None), program, program.motions[-1], load_config(tmp_path / "$config.dat"))


def test_the_end_after_branches_that_set_other_tools_is_not_resolved(tmp_path):
    """After IF ... $TOOL = TOOL_DATA[1] ... ELSE ... $TOOL = TOOL_DATA[2] ... ENDIF the flagged
    PTP P1 runs with tool 1 on one path and tool 2 on the other: two positions. It was resolved
    with the last tool in the routine's text (2) on both paths."""
    with pytest.raises(KrlDataError, match="depends on the path"):
        _end_of_flagged(tmp_path, _ending_at_p1(ASSIGNED.format(a=1, b=2)))


def _ending_at_p1(body: str) -> str:
    return body.replace("duration=1.2\nPTP P2", "duration=1.2\nPTP P1")


def test_the_end_after_branches_that_set_the_same_tool_is_resolved(tmp_path):
    end, *_ = _end_of_flagged(tmp_path, _ending_at_p1(ASSIGNED.format(a=1, b=1)))
    assert np.allclose(end.axes, J, atol=1e-6)  # P1 is J's TCP under tool 1


def test_a_tool_set_in_another_branch_is_not_the_motions(tmp_path):
    body = """
PTP XAX
IF $IN[1] THEN
  $TOOL = TOOL_DATA[2]
  PTP XAX
ELSE
  ;@krlopt duration=1.2
  PTP P1
ENDIF
"""
    with pytest.raises(KrlDataError, match="line 4, in another branch"):
        _end_of_flagged(tmp_path, body)


def test_a_tool_set_in_sequence_is_the_one_in_force(tmp_path):
    """$TOOL = 2 after $TOOL = 1, both on every path: P1 is resolved under tool 2, other axes than J
    (P1 is J's TCP under tool 1)."""
    body = """
$TOOL = TOOL_DATA[1]
PTP XAX
$TOOL = TOOL_DATA[2]
;@krlopt duration=1.2
PTP P1
"""
    end, *_ = _end_of_flagged(tmp_path, body)
    assert np.abs(np.asarray(end.axes) - J).max() > 1.0
    end, *_ = _end_of_flagged(tmp_path, body.replace("TOOL_DATA[2]", "TOOL_DATA[1]"))
    assert np.allclose(end.axes, J, atol=1e-6)
